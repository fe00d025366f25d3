"""How the tests start mountopt as its own process."""

import sys

#: ``python -m mountopt`` with Ctrl-C as a terminal gives it. A process started in the
#: background by a non-interactive shell (``pytest &`` in a script) inherits SIGINT ignored,
#: and so would every mountopt it starts; mountopt keeps such an inherited choice, as Unix
#: tools do. Tests that send SIGINT start mountopt with this.
MOUNTOPT_AS_FROM_A_TERMINAL = [
    sys.executable,
    "-c",
    "import runpy, signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "sys.argv[0] = 'mountopt'; runpy.run_module('mountopt', run_name='__main__', alter_sys=True)",
]
