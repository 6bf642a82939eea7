"""README "Extending biouuv" shows the two worked examples as they are in the package (a listing that drifted
from its file would teach the wrong thing)."""

from __future__ import annotations

import re

from support import ROOT


def test_the_readme_listings_are_the_files():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Extending biouuv", 1)[1].split("\n## ", 1)[0]
    listings = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    files = ["biouuv/cosim/algorithms/jacobi_noniterative.py", "biouuv/checks/mean_power.py"]
    assert len(listings) == len(files)
    for listing, name in zip(listings, files, strict=True):
        assert f"`{name}`" in section
        assert listing in (ROOT / name).read_text(encoding="utf-8"), f"README listing differs from {name}"
