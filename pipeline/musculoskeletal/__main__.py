"""``python -m pipeline.musculoskeletal PAGE``: rewrite the muscle-set format section of PAGE
(``docs/authoring.md``: the text between
:data:`~pipeline.musculoskeletal.muscle_set.REFERENCE_BEGIN` and ``REFERENCE_END``) from the
format's declaration; without PAGE, print the section."""

import sys
from pathlib import Path

from pipeline.musculoskeletal.muscle_set import format_reference, with_reference

if len(sys.argv) > 1:
    page = Path(sys.argv[1])
    page.write_text(with_reference(page.read_text(encoding="utf-8")), encoding="utf-8")
else:
    sys.stdout.write(format_reference())
