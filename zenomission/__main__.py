"""`python -m zenomission` runs the command-line interface."""

from zenomission.cli import main

main()
