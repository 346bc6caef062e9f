"""The paper's experiments (section 3) and ours beyond it: the framework
every experiment is made of, one module an experiment, and the registry
that runs them by name (``reachrl experiment NAME``)."""
