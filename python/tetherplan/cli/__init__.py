"""The `tetherplan` command, one module per sub-command."""
