"""``python -m staticdem.dynamics SCENE --out DIR``: the dynamics command on its own.

Expected failures print one line on stderr and exit with code 2, as ``staticdem`` does.
"""

from __future__ import annotations

import sys

from ..errors import StaticDemError
from .run import cli


def main(argv: list[str] | None = None) -> int:
    try:
        return cli(sys.argv[1:] if argv is None else argv)
    except StaticDemError as exc:
        print(f"staticdem dynamics: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("staticdem dynamics: interrupted; earlier outputs are untouched", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
