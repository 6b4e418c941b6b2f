"""Sentences from computed numbers, the layer above :mod:`aql.analysis` (numbers in, text out): each
notebook's verdict, the text alternatives of its figures, the shared formatters, the codebook."""
