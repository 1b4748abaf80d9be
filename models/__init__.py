"""Physics: the Drake plant of an arm, the paper's closed-form models, dynamics queries.

Knows designs (``design``) and Drake; knows nothing of studies.
"""
