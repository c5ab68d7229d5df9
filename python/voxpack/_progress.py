"""Progress of a packing: a tqdm bar when tqdm is installed (in a notebook,
its widget, through ``tqdm.auto``), plain lines on stderr otherwise.

The packing calls ``update(step, inserted, total, max_steps)`` at most ten
times a second, with the GIL taken back for the call, and ``close()`` once
the stepping is over.
"""

import sys
import time


class _Bar:
    """A tqdm bar of the particles in (as the command line's bar), the
    step as its postfix; tqdm itself limits how often it is drawn."""

    def __init__(self, tqdm):
        self._tqdm = tqdm
        self._bar = None

    def update(self, step, inserted, total, max_steps):
        if self._bar is None:
            self._bar = self._tqdm(
                total=total, unit="particle", desc="voxpack", leave=False, mininterval=0.5
            )
        self._bar.set_postfix_str(f"step {step} (at most {max_steps})", refresh=False)
        self._bar.update(inserted - self._bar.n)

    def close(self):
        if self._bar is not None:
            self._bar.close()


class _Lines:
    """One line on stderr every ``every`` seconds."""

    def __init__(self, every=10.0, stream=None):
        self._every = every
        self._stream = stream if stream is not None else sys.stderr
        self._next = time.monotonic() + every

    def update(self, step, inserted, total, max_steps):
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self._every
        print(
            f"voxpack: step {step} of at most {max_steps}, {inserted} of {total} particles in",
            file=self._stream,
            flush=True,
        )

    def close(self):
        pass


def reporter(progress):
    """The reporter for ``progress``: True (tqdm if installed, else lines),
    False or None (none), or an object with ``update`` and ``close``."""
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return _Lines()
        return _Bar(tqdm)
    if not progress:
        return None
    return progress
