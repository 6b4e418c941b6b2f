"""From runs to the paper's numbers: convergence, headline, inference, statistics, claims."""
