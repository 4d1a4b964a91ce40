"""The ``emdb`` command line, the composition root: the only place that knows every package.

``twin.cli.main`` parses the arguments; each subcommand is a module here with ``register(subparsers)`` and a typed
function of a config dataclass that the tests call directly.
"""
