"""The ``condperc`` command line: one small module per subcommand."""
