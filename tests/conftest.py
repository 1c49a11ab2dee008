"""Test-run settings: single-threaded BLAS (the problems are small; threads only contend on the
2-core machines the suite runs on), and Ctrl-C deliverable to the commands the tests start: a
suite started as a shell's background job inherits SIGINT ignored, which its children would
inherit too (a Python started that way never raises KeyboardInterrupt), and the tests that
interrupt a run could not tell."""

import os
import signal

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
