"""The paper (Guenter et al. 2007, section 3): its two tasks on the HOAP-3
arm, their configuration, the experiments that remake its figures and the
report that sets ours beside them.

Nothing is imported here, so the command line can read the catalogue of
experiments without loading the learners: import the modules themselves
(``reachrl.paper.tasks``, ``reachrl.paper.config``, ...).
"""
