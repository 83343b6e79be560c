"""``python -m pipeline.sweeps PAGE``: rewrite the generated part of ``docs/sweeps.md`` (every sweep-file key,
:func:`pipeline.sweeps.sweep_file.reference_section`), below its heading "## Every key"; without PAGE, print it."""

import sys
from pathlib import Path

from pipeline.sweeps.sweep_file import REFERENCE_HEADING, reference_section

if len(sys.argv) > 1:
    page = Path(sys.argv[1])
    prose = page.read_text(encoding="utf-8").split(REFERENCE_HEADING)[0] if page.exists() else ""
    page.write_text(prose + reference_section(), encoding="utf-8")
else:
    sys.stdout.write(reference_section())
