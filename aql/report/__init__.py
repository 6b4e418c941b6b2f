"""Sentences and documents from computed numbers: the layer above aql.analysis (numbers in, text out)."""
