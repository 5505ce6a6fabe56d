"""The kernel manager of ``make app`` (Voilà): at most ``max_kernels`` kernels at once.

Every page Voilà serves starts a kernel (about 110 MB here), and neither Voilà nor Jupyter
Server has a limit on how many. notebooks/voila.json makes this class Voilà's kernel
manager and sets the limit and the culling of idle kernels (Jupyter Server's
``MappingKernelManager.cull_*``); a page asked for beyond the limit gets HTTP 503 at once
("the server is busy"), before anything is started. Imported by Voilà only, never by
``import vbi``.
"""

from jupyter_server.services.kernels.kernelmanager import AsyncMappingKernelManager
from tornado.web import HTTPError
from traitlets import Integer

#: the page's heading and the HTTP status line of a page refused for the limit
BUSY = "The server is busy: try again in a minute"


class CappedKernelManager(AsyncMappingKernelManager):
    max_kernels = Integer(40, config=True,
                          help="Most kernels alive (or starting) at once; 0 for no limit.")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._admitted: set[str] = set()  # ids of the kernels being started

    async def start_kernel(self, *, kernel_id=None, **kwargs):
        if kernel_id is not None and kernel_id in self:  # an existing kernel: no new one
            return await super().start_kernel(kernel_id=kernel_id, **kwargs)
        # counted by id, so a kernel is counted once whether it is starting or started,
        # and a burst of requests cannot pass the check together (no await before the add)
        alive = set(self.list_kernel_ids()) | self._admitted
        if 0 < self.max_kernels <= len(alive):
            self.log.warning("Refused a kernel: %d of %d running", len(alive),
                             self.max_kernels)
            raise HTTPError(503, f"{len(alive)} kernels running", reason=BUSY)
        kernel_id = kernel_id or self.new_kernel_id()
        self._admitted.add(kernel_id)
        try:
            return await super().start_kernel(kernel_id=kernel_id, **kwargs)
        finally:
            self._admitted.discard(kernel_id)
