"""Analysis of runs and of the model's laws: figures and derived quantities."""
