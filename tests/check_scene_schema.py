#!/usr/bin/env python3
"""The scene schema (scenes/schema/scene.schema.json) against what it describes.

  (a) every shipped scene (scenes/*.json) is valid under the schema;
  (b) broken copies of a shipped scene (an unknown key, a wrong type, a negative dt, an
      unknown enum value, ...) are invalid under it;
  (c) the README's scene-key table names exactly the keys the schema defines;
  (d) given the drape binary, `drape validate` accepts the unbroken scene (exit 0) and
      refuses every broken copy (exit 2), so the schema is no looser than the parser on
      those cases and the parser no looser than the schema.

Usage: check_scene_schema.py SOURCE_DIR [DRAPE_BINARY]
Exits 77 (ctest SKIP_RETURN_CODE) when python3-jsonschema is not installed.
"""
import copy
import json
import pathlib
import re
import subprocess
import sys
import tempfile

SKIP = 77

try:
    import jsonschema
except ImportError:
    print("SKIP: python3-jsonschema is not installed (scripts/install-deps.sh installs it)")
    sys.exit(SKIP)

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


def resolve(node, root):
    """The node with a local $ref merged in (the node's own keys win)."""
    while "$ref" in node:
        target = root
        for part in node["$ref"].lstrip("#/").split("/"):
            target = target[part]
        merged = dict(target)
        merged.update({k: v for k, v in node.items() if k != "$ref"})
        node = merged
    return node


def schema_keys(node, root, prefix=""):
    """Every leaf key path: `time.dt`, `particles[].lattice.min`, `cloth[].bend.diagonal`."""
    keys = set()
    for key, child in resolve(node, root).get("properties", {}).items():
        child = resolve(child, root)
        path = prefix + key
        items = resolve(child.get("items", {}), root) if child.get("type") == "array" else {}
        if "properties" in child:
            keys |= schema_keys(child, root, path + ".")
        elif "properties" in items:
            keys |= schema_keys(items, root, path + "[].")
        else:
            keys.add(path)
    return keys


def expand(cell):
    """`{planes,spheres}[].friction` -> planes[].friction, spheres[].friction."""
    match = re.search(r"\{([^{}]*)\}", cell)
    if not match:
        return [cell]
    out = []
    for choice in match.group(1).split(","):
        out += expand(cell[: match.start()] + choice.strip() + cell[match.end():])
    return out


def readme_keys(readme):
    """The first cell of every row of the table under the heading `## Scene keys`."""
    keys, inside = [], False
    for line in readme.splitlines():
        if line.startswith("## "):
            inside = line.strip() == "## Scene keys"
            continue
        if inside:
            match = re.match(r"\|\s*`([^`]+)`\s*\|", line)
            if match:
                keys += expand(match.group(1))
    return keys


def broken_copies(scene):
    """(what, scene) pairs, each invalid for exactly one reason."""
    def edit(change):
        s = copy.deepcopy(scene)
        change(s)
        return s
    return [
        ("unknown top-level key", edit(lambda s: s.__setitem__("gravty", [0, -9.81, 0]))),
        ("unknown key in an emitter", edit(lambda s: s["emitters"][0].__setitem__("sped", 1.0))),
        ("wrong type: dt as a string", edit(lambda s: s["time"].__setitem__("dt", "0.002"))),
        ("wrong type: a vector of 2", edit(lambda s: s.__setitem__("gravity", [0, -9.81]))),
        ("negative dt", edit(lambda s: s["time"].__setitem__("dt", -0.002))),
        ("bad enum: integrator", edit(lambda s: s["time"].__setitem__("integrator", "rk45"))),
        ("bad enum: precision", edit(lambda s: s.__setitem__("precision", "double"))),
        ("steps and duration together", edit(lambda s: s["time"].__setitem__("steps", 10))),
        ("missing required emitter mass", edit(lambda s: s["emitters"][0].pop("mass"))),
        ("restitution above 1", edit(lambda s: s["planes"][0].__setitem__("restitution", 1.5))),
        ("zero plane normal", edit(lambda s: s["planes"][0].__setitem__("normal", [0, 0, 0]))),
        ("non-integer max_particles", edit(lambda s: s["emitters"][0].__setitem__("max_particles", 10.5))),
    ]


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__)
        return 2
    source = pathlib.Path(sys.argv[1])
    drape = pathlib.Path(sys.argv[2]) if len(sys.argv) == 3 else None
    schema = json.loads((source / "scenes" / "schema" / "scene.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)

    # (a) every shipped scene
    scenes = sorted((source / "scenes").glob("*.json"))
    check(len(scenes) >= 10, f"expected the shipped scenes under scenes/, found {len(scenes)}")
    for path in scenes:
        for error in validator.iter_errors(json.loads(path.read_text())):
            failures.append(f"{path.name}: {'/'.join(map(str, error.absolute_path))}: {error.message}")

    # (b) broken copies of the default scene
    base = json.loads((source / "scenes" / "fountain.json").read_text())
    check(validator.is_valid(base), "fountain.json must be valid before it is broken")
    broken = broken_copies(base)
    for what, scene in broken:
        check(not validator.is_valid(scene), f"the schema accepts a broken scene ({what})")

    # (c) the README's table against the schema
    table = readme_keys((source / "README.md").read_text())
    defined = schema_keys(schema, schema)
    duplicates = sorted({k for k in table if table.count(k) > 1})
    check(not duplicates, f"README's scene-key table lists keys twice: {duplicates}")
    missing = sorted(defined - set(table))
    extra = sorted(set(table) - defined)
    check(not missing, f"README's scene-key table lacks keys the schema defines: {missing}")
    check(not extra, f"README's scene-key table lists keys the schema does not define: {extra}")

    # (d) the parser on the same copies
    if drape is not None and drape.exists():
        with tempfile.TemporaryDirectory() as tmp:
            def validate(name, scene):
                path = pathlib.Path(tmp) / f"{name}.json"
                path.write_text(json.dumps(scene))
                return subprocess.run([str(drape), "validate", str(path)], capture_output=True, text=True)
            result = validate("unbroken", base)
            check(result.returncode == 0, f"drape validate refuses fountain.json (exit {result.returncode}): {result.stderr}")
            for index, (what, scene) in enumerate(broken):
                result = validate(f"broken_{index}", scene)
                check(result.returncode == 2,
                      f"drape validate gives exit {result.returncode}, not 2, for a broken scene ({what})")
    elif drape is not None:
        print(f"note: {drape} does not exist; the parser half (d) is not run")

    print(f"{len(scenes)} scenes, {len(broken)} broken copies, {len(defined)} schema keys checked")
    for failure in failures:
        print("FAIL:", failure)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
