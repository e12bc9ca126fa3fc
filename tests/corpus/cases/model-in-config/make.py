import os
open("c.yaml", "w").write(f"orientation: {{model: {os.path.abspath('m.json')}}}\n")
