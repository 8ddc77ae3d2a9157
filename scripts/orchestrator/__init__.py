"""The ptz command's orchestration (scripts/ptz_network.py): supervision of node processes and the
graph each subcommand starts."""
