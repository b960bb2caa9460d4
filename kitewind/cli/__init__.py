"""Command-line interface (typer). One module per command; heavy imports inside bodies."""
