"""Optional pipelining of the physics: the plant integrated in a child process, ahead of the
board loop, so that the firmware, sensors and radio run on one core while the model's RK4 runs
on the other (lockstep only; the result is identical to the in-process plant, which a test
checks, because the physics is open loop: nothing the firmware does acts on it).

The child (``multiprocessing`` spawn context, so no state of the parent is shared) rebuilds the
plant from picklable parts (parameters, initial state, the body-input function) and sends
blocks of truth rows through a pipe; the pipe's buffer bounds how far it runs ahead.
"""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import pickle

import numpy as np

from rfv.errors import RfvError
from rfv.sil.plant import TRUTH_COLUMNS, ModeEvent, Plant

NCOL = len(TRUTH_COLUMNS)


def _child(conn, params: dict, s0, inputs, period, substeps, block, parent_pid=None):
    from rfv import children
    from rfv.model.params import Params

    children.die_with_parent(parent_pid)  # also if the parent is killed or crashes

    plant = Plant(Params(**params), s0, inputs, period_s=period, substeps=substeps)
    last = None
    n_events = 0
    try:
        while True:
            rows = plant.advance_many(block, last)  # the rows of per-period advance(), float for float
            last = rows[-1][-1]
            ev = [dataclasses.astuple(e) for e in plant.events[n_events:]]
            n_events = len(plant.events)
            conn.send_bytes(np.asarray(rows, dtype=float).tobytes())
            conn.send((ev, plant.t))
    except (BrokenPipeError, EOFError, KeyboardInterrupt):
        pass
    except Exception as exc:  # e.g. an input function that raises: the parent says it in one line
        try:
            conn.send_bytes(b"")  # an empty block marks an error; the message follows
            conn.send(f"{type(exc).__name__}: {exc}")
        except OSError:
            pass


class PhysicsWorker:
    def __init__(self, params, s0, inputs, period: float, substeps: int, block: int):
        """``inputs``: t -> (FzB, MxB, MyB, MzB) or None; it is sent to the child, so it must
        pickle (a module-level function, or a functools.partial of one, as Scenario.inputs_for gives)."""
        try:
            pickle.dumps(inputs)
        except Exception as e:  # pickle raises PicklingError, AttributeError or TypeError
            raise ValueError(f"parallel_physics needs body inputs that pickle ({e})") from None
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(target=_child, args=(child, dataclasses.asdict(params), list(s0), inputs,
                                                     period, substeps, block, os.getpid()), daemon=True)
        self.proc.start()
        child.close()
        self.shape = (block, substeps + 1, NCOL)
        self.events: list[ModeEvent] = []
        self.t = 0.0
        self.nodes = None  # the last block's rows as one array (see next_block)

    def next_block(self) -> list[list[list[float]]]:
        """The next block of truth rows; RfvError if the child failed or ended."""
        try:
            data = self._conn.recv_bytes()
            if not data:
                raise RfvError(f"the physics child process failed: {self._conn.recv()}")
            ev, self.t = self._conn.recv()
        except (EOFError, OSError):
            self.proc.join(timeout=2)
            raise RfvError(f"the physics child process (pid {self.proc.pid}) ended unexpectedly "
                           f"(exit code {self.proc.exitcode})") from None
        rows = np.frombuffer(data, dtype=float).reshape(self.shape)
        self.events += [ModeEvent(*e) for e in ev]
        self.nodes = rows[:, 1:, :].reshape(-1, NCOL)  # as Plant.advance_many's nodes: each period's rows after its first
        return rows.tolist()

    def close(self) -> None:
        self._conn.close()
        if self.proc.is_alive():
            self.proc.terminate()
        self.proc.join(timeout=2)
