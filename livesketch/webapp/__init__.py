"""The livesketch web app: a Gradio page over the library, mounted in FastAPI with share links.

``server.create_app(AppConfig(...))`` returns the FastAPI app and its services; ``app.py`` at the
repository root runs it with uvicorn. Modules: config (settings), guard (the middleware in front:
body caps, upload store cap, forwarded headers, security headers), services (the long-lived
parts), jobs (one run at a time, bounded queue, a share per visitor), ray_runner (the same over a
pool of Ray actors), priors (loading and failures), capacity (GPU or not, limits per device,
measured step times), forms (the Run inputs checked, whatever JSON they are), runs (a request ->
animate/fit -> a published result), zerogpu (a run as several resuming ZeroGPU calls), records
(each run's durable record, by id), tracking (a job followed into its record, resumed after a
restart), results (stored outputs, published atomically), share (``/a/<id>.svg`` and the
downloads), sketches (editor <-> Sketch as numbers), views (HTML fragments), handlers (what events
do), ui (layout and wiring).
"""
