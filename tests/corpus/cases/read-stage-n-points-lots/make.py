# the stage file `stage table` writes for a bare table, its header edited
import json
from pathlib import Path

from tests.clouds import table_stage_file

table_stage_file(Path("table.ply"), lambda header: json.dumps({**json.loads(header), "n_points": "lots"}))
