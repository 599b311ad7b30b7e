"""Progress a person watching a terminal sees: one bar of a run's trials or env steps (tqdm's
where it is installed, else a line of text redrawn in place), shared by `gsbfn train` on a
terminal and the Python API's `learn(progress_bar=True)`. A log (not a terminal) gets plain lines
instead: the bar's every tenth here, `gsbfn train`'s progress lines there."""

from __future__ import annotations

import sys


def is_terminal(stream) -> bool:
    """The stream is a terminal, where a bar redrawn in place reads as one (a log gets lines)."""
    return bool(getattr(stream, "isatty", lambda: False)())


def progress_bar(total: int, unit: str = "step", out=None, initial: int = 0, desc: str | None = None):
    """A bar of `total` units (`initial` of them done: a resumed run's), on `out` (stderr):
    tqdm's where it is installed, else a TextBar. Both take update(n), set_postfix_str(text), close()."""
    out = out or sys.stderr
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return TextBar(total, unit, out, initial, desc)
    return tqdm(total=total, unit=unit, file=out, initial=initial, desc=desc)


class TextBar:
    """The progress bar without tqdm: on a terminal one line rewritten in place, else a line at
    every tenth of the total."""

    WIDTH = 30

    def __init__(self, total: int, unit: str = "step", out=None, initial: int = 0, desc: str | None = None):
        self.total, self.unit, self.n, self.out = total, unit, initial, out or sys.stderr
        self.prefix = "" if desc is None else f"{desc} "
        self.postfix = ""
        self.tty = is_terminal(self.out)
        self._shown = -1  # (the tenth last shown on a log)

    def update(self, n: int):
        self.n += n
        if self.tty:
            self._draw()
        else:
            tenth = 10 * self.n // self.total
            if tenth != self._shown:
                self._shown = tenth
                print(f"{self.prefix}{self.n}/{self.total} {self.unit}s ({100 * self.n // self.total} %)",
                      file=self.out, flush=True)

    def set_postfix_str(self, text: str):
        self.postfix = text
        if self.tty:
            self._draw()

    def _draw(self):
        done = self.WIDTH * self.n // self.total
        tail = f", {self.postfix}" if self.postfix else ""
        # (\033[K clears what a longer earlier line left at the end)
        print(f"\r{self.prefix}[{'#' * done}{'.' * (self.WIDTH - done)}] {self.n}/{self.total} {self.unit}s{tail}\033[K",
              end="", file=self.out, flush=True)

    def close(self):
        if self.tty:
            print(file=self.out, flush=True)
