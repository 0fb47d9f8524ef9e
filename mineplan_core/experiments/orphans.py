"""No orphans: the sweep's forkserver imports this first (its preload list), so it,
and so every worker it forks (`engines._quiet_worker`), ends with the sweep process,
even a sweep ended by SIGKILL. Without it the forkserver outlived a killed sweep,
its workers solving on and holding the caller's pipes open.

Importing the module is the act: the forkserver's parent is the sweep process.
"""

from __future__ import annotations

import os

from .. import interrupt

interrupt.die_with_parent(os.getppid())
