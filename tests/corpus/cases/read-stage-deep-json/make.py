# the stage file `stage table` writes for a bare table, its header edited
from pathlib import Path

from tests.clouds import table_stage_file

table_stage_file(Path("table.ply"), lambda header: "[" * 100_000 + "]" * 100_000)
