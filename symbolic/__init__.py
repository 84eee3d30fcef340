"""BDD engine (ALGORITHM.md sections 3 to 7 on BDDs): ``symbolic.solver.solve_symbolic``."""
