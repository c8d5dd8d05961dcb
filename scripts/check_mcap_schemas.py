"""Validates every message of quadplan's MCAP exports against Foxglove's
published JSON Schemas, read with the `mcap` reader from PyPI: code
independent of quadplan's own (docs/flying.md, "Foxglove and Lichtblick").

Set-up (once; PyPI and the npm registry):

    pip install mcap jsonschema
    npm pack @foxglove/schemas && tar xzf foxglove-schemas-*.tgz
    node -e 'const s=require("./package/dist/jsonschema/index.js"), fs=require("fs");
      fs.mkdirSync("schemas",{recursive:true});
      for (const [k,v] of Object.entries(s)) fs.writeFileSync("schemas/"+k+".json", JSON.stringify(v))'

Usage: python3 scripts/check_mcap_schemas.py FILE.mcap... (run where
`schemas/` is, or set FOXGLOVE_SCHEMAS=DIR). Exit 1 when a message of a
`foxglove.*` schema is not valid against the published schema.
"""
import collections
import json
import os
import sys

import jsonschema
from mcap.reader import make_reader

def check(path):
    counts = collections.Counter(); errors = 0
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages():
            name = schema.name if schema else None
            counts[(channel.topic, name, channel.message_encoding, schema.encoding if schema else None)] += 1
            data = json.loads(message.data)
            if name and name.startswith("foxglove."):
                published = json.load(open(os.path.join(os.environ.get("FOXGLOVE_SCHEMAS", "schemas"), name.split(".", 1)[1] + ".json")))
                v = jsonschema.Draft202012Validator(published)
                errs = list(v.iter_errors(data))
                if errs:
                    errors += 1
                    if errors < 5:
                        print(path, channel.topic, errs[0].message[:200], list(errs[0].path))
                embedded = json.loads(schema.data)
                if counts[(channel.topic, name, channel.message_encoding, schema.encoding)] == 1:
                    same = embedded.get("properties", {}).keys() == published["properties"].keys()
                    print(f"  {channel.topic}: embedded schema {name} has the published properties: {same}")
    for k, n in counts.items():
        print(f"  {k}: {n} messages")
    print(f"{path}: {sum(counts.values())} messages, {errors} invalid against the published schemas")
    return errors

sys.exit(1 if sum(check(p) for p in sys.argv[1:]) else 0)
