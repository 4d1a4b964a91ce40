"""CLI subcommands: each module exposes ``register(subparsers)`` and a typed function of a config dataclass."""
