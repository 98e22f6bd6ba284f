"""The ``humanise`` command: thin subcommands over the library."""
