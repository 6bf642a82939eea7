"""Lighthill's elongated-body closed form of the tail's period-mean thrust, power and efficiency, from the
reference joint trajectory alone (thin wrapper of :mod:`biouuv.components.tail.elongated_body`).

Usage: .venv/bin/python tools/tail_closed_form.py [--speeds U ...] [--rel-tol R] [--samples N]
"""

from biouuv.components.tail.elongated_body import main

if __name__ == "__main__":
    raise SystemExit(main())
