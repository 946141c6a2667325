"""The demonstration studio: a web app for studies and everyday use.

``parcc serve`` runs it; :func:`parcc.studio.app.create_app` builds the FastAPI
app for tests or for mounting elsewhere.  See ``docs/studio.md``.  This package
imports nothing itself, so that :mod:`parcc.studio.db` (which ``parcc report``
reads) does not need the web stack of the ``[studio]`` extra.
"""
