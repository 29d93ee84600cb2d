"""Run every benchmark in turn: ``python benchmarks/bench_all.py [--quick|--full]``.

Each script runs in its own process (so peak-memory figures do not mix) and
prints its Markdown tables; the exit status is non-zero if any target FAILs.
"""

import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = ["bench_topology.py", "bench_spectral.py", "bench_simulation.py",
           "bench_refinement.py", "bench_admissible.py", "bench_modal.py", "bench_io.py",
           "bench_agent.py"]


def main():
    flags = [a for a in sys.argv[1:] if a in ("--quick", "--full")]
    status = 0
    for name in SCRIPTS:
        print(f"\n<!-- {name} {' '.join(flags)} -->", flush=True)
        rc = subprocess.call([sys.executable, os.path.join(HERE, name)] + flags)
        status = status or rc
    return status


if __name__ == "__main__":
    sys.exit(main())
