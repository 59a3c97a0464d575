"""The CLI's commands, one module each: every module has ``register(subparsers)``.

Add a command by writing a module here and naming it in :data:`COMMANDS`.
"""

COMMANDS: tuple[str, ...] = (
    "run", "plot", "model", "compare", "bench", "sweep", "chart", "tune", "render", "view", "faults",
    "export", "robots", "robot",
)
