"""Print the VCUUV tail model's numbers beside REFERENCE.md (thin wrapper).

Usage: .venv/bin/python tools/tail_report.py [--speed U_m_per_s] [--samples N] [--timing] [--hydraulics]
"""

from biouuv.components.tail.report import main

if __name__ == "__main__":
    raise SystemExit(main())
