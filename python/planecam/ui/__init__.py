"""``planecam ui``: click points on a photo in a browser, get the camera, see it drawn back.

A local page (``static/``) and a standard-library HTTP server (:mod:`.server`) around one JSON
endpoint (:func:`.api.solve`), which reads the request (:mod:`.request`), derives what the page
shows and draws (:mod:`.quantities`) and writes the exports (:mod:`.exports`). No dependency
beyond the package's own.
"""

from .api import estimate_kwargs, solve
from .server import UIServer, run, start

__all__ = ["UIServer", "estimate_kwargs", "run", "solve", "start"]
