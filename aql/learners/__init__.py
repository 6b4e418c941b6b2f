"""The learners: the paper's equations (1)-(6) and the one loop of Tables I and II."""
