"""The mathematics of each system: Params, equations of motion, energies, ODE right-hand sides.

Nothing here imports a simulator; ``envs`` and ``baselines`` both build on these modules.
"""
