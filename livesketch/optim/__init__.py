"""The optimiser: settings -> field and passes -> the loop -> outputs.

``config`` (what a run is asked to do), ``passes`` (what a step is made of), ``loop`` (render ->
augment -> loss -> step), with ``recipes``, ``schedule``, ``augment`` and ``timing`` beside it;
``checkpoint`` and ``provenance`` (what a run writes and records); ``animate`` (SDS from a
text-to-video prior) and ``fit`` (an image loss against a reference video, read by ``reference``)
are the two entry points.
"""
