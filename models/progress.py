"""A one-line progress bar with running (exponentially averaged) losses.

On a terminal the line is redrawn in place; otherwise (CI logs, files) a
plain line is printed every `every` steps and at the end.
"""
import sys
import time


class ProgressBar:
    def __init__(self, total, start=0, stream=None, every=50, smoothing=0.9, width=24):
        self.total, self.step, self.every = total, start, every
        self.stream = stream or sys.stderr
        self.smoothing, self.width = smoothing, width
        self.running = {}
        self.t0, self.start = time.monotonic(), start
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, losses):
        """losses: {name: float} of the step just finished."""
        self.step += 1
        for k, v in losses.items():
            old = self.running.get(k)
            self.running[k] = v if old is None else self.smoothing * old + (1 - self.smoothing) * v
        if self.tty or self.step % self.every == 0 or self.step == self.total:
            self.stream.write(("\r" if self.tty else "") + self.line() + ("" if self.tty else "\n"))
            self.stream.flush()

    def line(self):
        frac = self.step / max(self.total, 1)
        filled = int(round(frac * self.width))
        rate = (self.step - self.start) / max(time.monotonic() - self.t0, 1e-9)
        losses = " ".join(f"{k} {v:.4g}" for k, v in self.running.items())
        return (f"step {self.step}/{self.total} [{'#' * filled}{'.' * (self.width - filled)}] "
                f"{100 * frac:3.0f}% {losses} {rate:.1f} it/s")

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
