"""The run-time: the master, its schemes and the compiled loop that runs them.

``master`` owns a run's buffers, builds the plan and turns the loop's failures into
typed errors (``errors``); ``schemes`` names the Jacobi, Gauss-Seidel and iterative
masters; ``native`` is the compiled co-simulation loop (C99, built at install; a C
compiler is an install requirement) that executes the plan every exchange step.
"""
