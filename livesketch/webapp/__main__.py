"""``python -m livesketch.webapp [--port P] [--host H] [--results-dir DIR] ...``: serve the web app
(flags: ``--help``)."""

from livesketch.webapp.launch import main

main(prog="python -m livesketch.webapp")
