"""Subcommands of the symbeam CLI."""
