"""The paper's controller as a library: planner, estimator, tasks, controller, loop, safety."""
