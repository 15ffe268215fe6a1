#!/usr/bin/env python3
"""Feeds raytracer hundreds of broken variants of valid scenes.

For every variant the binary must either render (exit 0, output written) or
fail cleanly: exit status 1, exactly one line on stderr that starts with
"raytracer: " (warnings aside), and no output file. A crash, a hang, an
internal error (exit 2) or a partial file fails the test.

    mutate_scenes.py RAYTRACER SCENE.json [SCENE.json ...]

Variants: every key removed in turn; every value replaced by a string, a
boolean, null, an empty array, a negative number, zero, a huge number and
NaN/Infinity tokens (which JSON does not allow); every array shortened;
truncated and syntactically broken files; missing mesh/texture files; an
unwritable output path.
"""
import copy
import json
import os
import subprocess
import sys
import tempfile


def paths(node, prefix=()):
    """Every (path, value) in a JSON document."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from paths(v, prefix + (i,))


def get_parent(doc, path):
    node = doc
    for p in path[:-1]:
        node = node[p]
    return node


def variants(doc):
    for path, value in list(paths(doc)):
        if not path:
            continue
        name = "/".join(map(str, path))
        parent_path = path[:-1]
        # Remove the key (objects only; removing list items shifts meaning
        # but is still a valid test).
        d = copy.deepcopy(doc)
        parent = get_parent(d, path)
        del parent[path[-1]]
        yield "remove " + name, json.dumps(d)
        replacements = ["0.2", True, None, [], -1, 0, 1e30, {"x": 1}]
        if isinstance(value, list) and value:
            replacements.append(value[:-1])
            replacements.append(value + [value[-1]])
        for r in replacements:
            d = copy.deepcopy(doc)
            get_parent(d, path)[path[-1]] = r
            yield "set %s = %r" % (name, r), json.dumps(d)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            for token in ("NaN", "Infinity", "-Infinity", "1e999"):
                d = copy.deepcopy(doc)
                get_parent(d, path)[path[-1]] = "@@TOKEN@@"
                yield "set %s = %s" % (name, token), json.dumps(d).replace('"@@TOKEN@@"', token)
    text = json.dumps(doc, indent=1)
    for cut in (1, len(text) // 3, len(text) // 2, len(text) - 2):
        yield "truncated at %d" % cut, text[:cut]
    yield "trailing comma", text[:-1].rstrip().rstrip("}") + ",}"
    yield "empty file", ""
    yield "not an object", "[1, 2, 3]"


def run(binary, scene_text, folder, label, output_name="out.ppm", keep_scene=None):
    scene_path = os.path.join(folder, "scene.json")
    with open(scene_path, "w") as f:
        f.write(scene_text)
    output = os.path.join(folder, output_name)
    if os.path.exists(output):
        os.remove(output)
    try:
        p = subprocess.run([binary, scene_path, "1", output], capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        return "%s: timed out" % label
    lines = [l for l in p.stderr.splitlines() if not l.startswith("raytracer: warning:")]
    if p.returncode == 0:
        if not os.path.exists(output):
            return "%s: exit 0 but no output" % label
        return None
    if p.returncode != 1:
        return "%s: exit status %d (stderr: %s)" % (label, p.returncode, p.stderr.strip()[:300])
    if len(lines) != 1 or not lines[0].startswith("raytracer: "):
        return "%s: expected one error line, got %r" % (label, p.stderr[:300])
    if os.path.exists(output):
        return "%s: failed but left an output file" % label
    leftovers = [n for n in os.listdir(folder) if n.startswith(".")]
    if leftovers:
        return "%s: left temporary files %s" % (label, leftovers)
    return None


def shrink(doc):
    """Keep renders fast: at most 48x32 pixels."""
    cam = doc.get("camera")
    if isinstance(cam, dict):
        cam["width"], cam["height"] = 48, 32
    return doc


def main():
    binary = sys.argv[1]
    scenes = sys.argv[2:]
    failures, count = [], 0
    with tempfile.TemporaryDirectory() as folder:
        for scene in scenes:
            with open(scene) as f:
                doc = shrink(json.load(f))
            # Copy assets the scene refers to by relative path.
            base = os.path.dirname(os.path.abspath(scene))
            for path, value in paths(doc):
                if path and path[-1] in ("filename", "texture") and isinstance(value, str):
                    get_parent(doc, path)[path[-1]] = os.path.join(base, value)
            for label, text in variants(doc):
                count += 1
                problem = run(binary, text, folder, os.path.basename(scene) + ": " + label)
                if problem:
                    failures.append(problem)
            # Output that cannot be written.
            count += 1
            problem = run(binary, json.dumps(doc), folder, "unwritable output", "no/such/folder/out.ppm")
            if problem:
                failures.append(problem)
    for f in failures:
        print("FAIL " + f)
    print("mutated scenes: %d passed, %d failed" % (count - len(failures), len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
