"""The livesketch web app: a Gradio page over the library, mounted in FastAPI with share links.

``create_app(AppConfig(...))`` builds the server; ``app.py`` at the repository root runs it.
"""
