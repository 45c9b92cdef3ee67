"""The `quadarm` subcommands: one frozen dataclass each, its fields are the flags."""
