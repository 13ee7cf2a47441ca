"""The page of `cargo xtask view` in a real browser: headless Chromium from file://.

For the paper's spec and `mixed-spacecraft`, the xtask binary writes the page (with
`--simulate`); Chromium opens it three times (the undeformed vehicle, one mode animated at a
fixed phase, the motion at t = 0), reads the status the page writes into `#status` (every
uncaught exception, unhandled rejection and `console.error` is kept there) and takes a
screenshot. Any error fails the check, as does an `Uncaught` in Chromium's console log.

The pixels are checked against what must be there, with the fixed camera the page reports
(a body point p is at pixel `canvas + centre + scale (p . right, -p . up)`) and the geometry
computed here from the spec itself (`r0(x) = R_p (d_p + (x1, x2, 0))`, `tomllib`):
- undeformed: the cell centres of each plate show that plate's colour; the body axes e1 and
  e3 are drawn in their colours; for the paper's reflected plate 2 (`axes = -Id`) its
  pixels lie on the side of `-e2` (left of O in the default view), and the place where it
  would be without the reflection shows plate 1;
- a mode at amplitude 0 (the shape as colour only, the plates in place): every cell whose
  deflection is clearly positive is red, clearly negative blue, by the sign the page's data
  give; the same mode at the default amplitude differs (the plates deform);
- the motion at t = 0: the plates where the attitude `G(0)` of the data puts them (the
  paper's X(0) turns the body a quarter turn about e1), coloured as undeflected, and both
  plots drawn.

For `boom-craft` (two plates and two beams) the page must also draw the beams: the page
reports the polyline nodes it drew (`beam_nodes`, canvas pixels) and the count of segments,
and these must be where `r0(s) = r_b + s e'_1` of the spec puts them, with the beam's colour
in the screenshot there. A beam mode (`boom-1 (e2) 1`, as `analyze` labels it) at the default
amplitude moves the nodes to `exp([theta]x) (r0 + w_2 e'_2 + w_3 e'_3)`, computed here from the
page's data, and visibly off their place at amplitude 0; a frame of the motion puts them at
`G (r0 + w_2 e'_2 + w_3 e'_3)` of that frame. `boom-array` (four beams, no plate) draws its
beams in place, with the farthest tip as the length unit.

For `fe-array` (a panel and a mast from modal data) the page's data must carry the mast's
name, interface point A, frame R and centre of mass c as computed here from the spec and its
modal-data file (`c - A` from the coupling block `M_tr = -m [c - A]x` of `M_A^all`, in SI
units, turned by R); the page reports where it drew A and c (`modal_points`), which must be
their projections, with the square marker in the mast's colour around A, the disc at c, and
the FE axes y and z (those not along the mast) in their colours from A along `R e_j`. The same
spec with a mirrored FE frame (`det R = -1`, the FE x axis reversed) must hang the mast below
A, nothing drawn where the unmirrored centre is. The mode labels are `analyze --json`'s (`mast
mode 7`), in the mode table too, and the legend says the elastic motion is not drawn; a mode
with a body rotation and a frame of the motion move A and c rigidly with the body
(`exp([theta]x)`, `G`).

Chromium is installed from the distribution's packages when absent; where that fails, the
check is skipped with a message. Pillow reads the screenshots.

    python tests/view/browser_check.py target/release/xtask [--figure generated/figures/view.png]
"""

import argparse
import json
import math
import pathlib
import shutil
import subprocess
import sys
import tempfile
import tomllib

from PIL import Image

ROOT = pathlib.Path(__file__).resolve().parents[2]
WINDOW = (1280, 1000)
BACKGROUND = (255, 255, 255)
QUANTUM = 999.0
AXIS_COLOURS = {"e1": (0xD6, 0x27, 0x28), "e3": (0x22, 0x22, 0x22)}
# The colours of a modal appendage's FE axes x, y, z (those of the body axes e1, e2, e3).
FE_AXIS_COLOURS = [(0xD6, 0x27, 0x28), (0x2C, 0xA0, 0x2C), (0x22, 0x22, 0x22)]
# The units of a modal-data file, to metres and kilograms.
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254, "ft": 0.3048}
MASS_UNITS = {"kg": 1.0, "g": 1e-3, "t": 1e3, "lbm": 0.45359237, "slug": 14.593902937206364}
PLOT_LINE = (0x1F, 0x4E, 0x9C)
# A mode's frame at N = 4096 must draw in less than this (mean of 20 frames; headless,
# software rendering, on a shared machine; an animation at 60 frames per second has 16 ms).
SMOOTH_FRAME_MS = 50.0


def fail(message: str) -> None:
    print(f"FAIL: {message}")
    sys.exit(1)


def find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def chromium_or_skip() -> str:
    """Chromium, installed with apt-get when absent; exits 0 with a message if impossible."""
    browser = find_chromium()
    if browser:
        return browser
    print("Chromium not found: installing it (apt-get install chromium)")
    try:
        subprocess.run(["apt-get", "update"], check=True, stdout=subprocess.DEVNULL)
        subprocess.run(["apt-get", "install", "-y", "chromium"], check=True,
                       stdout=subprocess.DEVNULL, env={"DEBIAN_FRONTEND": "noninteractive",
                                                       "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"})
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"SKIP: the browser check needs Chromium, which could not be installed ({e})")
        sys.exit(0)
    browser = find_chromium()
    if not browser:
        print("SKIP: the browser check needs Chromium, not on PATH after apt-get install")
        sys.exit(0)
    return browser


def chromium(browser: str, profile: pathlib.Path, args: list[str]) -> subprocess.CompletedProcess:
    command = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
               "--force-device-scale-factor=1", f"--window-size={WINDOW[0]},{WINDOW[1]}",
               f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0",
               "--virtual-time-budget=3000", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def console_errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if "CONSOLE" in line and "Uncaught" in line]


def open_page(browser: str, work: pathlib.Path, page: pathlib.Path, fragment: str, shot: pathlib.Path):
    """The page's status (from the DOM) and its screenshot."""
    url = page.resolve().as_uri() + fragment
    dom = chromium(browser, work / "profile-dom", ["--dump-dom", url])
    if dom.returncode != 0:
        fail(f"chromium --dump-dom {url}: exit {dom.returncode}\n{dom.stderr}")
    start = dom.stdout.find('<pre id="status"')
    if start < 0:
        fail(f"{url}: no #status in the DOM")
    start = dom.stdout.index(">", start) + 1
    end = dom.stdout.index("</pre>", start)
    text = dom.stdout[start:end].replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    if not text.strip():
        fail(f"{url}: the page wrote no status (its script did not run to the end)")
    status = json.loads(text)
    errors = status["errors"] + console_errors(dom.stderr)
    shot_run = chromium(browser, work / "profile-shot", [f"--screenshot={shot}", url])
    errors += console_errors(shot_run.stderr)
    if errors:
        fail(f"{url}: errors in the page:\n  " + "\n  ".join(errors))
    if not status.get("ready"):
        fail(f"{url}: the page is not ready: {status}")
    if shot_run.returncode != 0 or not shot.exists():
        fail(f"chromium --screenshot {url}: exit {shot_run.returncode}\n{shot_run.stderr}")
    return status, Image.open(shot).convert("RGB")


def run_view(xtask: str, spec_file: pathlib.Path, work: pathlib.Path, *options: str) -> None:
    """`xtask view --spec SPEC [options] --out WORK`; fails the check on a non-zero exit."""
    run = subprocess.run([xtask, "view", "--spec", str(spec_file), *options, "--out", str(work)],
                         cwd=ROOT, capture_output=True, text=True)
    if run.returncode != 0:
        fail(f"xtask view --spec {spec_file}: exit {run.returncode}\n{run.stderr}")
    print(run.stdout.strip())


def page_data(page: pathlib.Path) -> dict:
    html = page.read_text()
    marker = '<script type="application/json" id="data">'
    start = html.index(marker) + len(marker)
    return json.loads(html[start:html.index("</script>", start)])


# Geometry from the spec file, independently of the page.
def rodrigues(theta: list[float]) -> list[list[float]]:
    """exp([theta]x), rows."""
    angle = math.sqrt(sum(x * x for x in theta))
    if angle < 1e-12:
        return [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    k = [x / angle for x in theta]
    c, s, v = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return [[c + k[0] * k[0] * v, k[0] * k[1] * v - k[2] * s, k[0] * k[2] * v + k[1] * s],
            [k[1] * k[0] * v + k[2] * s, c + k[1] * k[1] * v, k[1] * k[2] * v - k[0] * s],
            [k[2] * k[0] * v - k[1] * s, k[2] * k[1] * v + k[0] * s, c + k[2] * k[2] * v]]


def axes_of(entry: dict) -> list[list[float]]:
    """The axes (columns of R) of a plate or beam entry of the spec."""
    if "axes" in entry:
        return entry["axes"]
    if entry.get("orientation", "identity") == "inverted":
        return [[-1, 0, 0], [0, -1, 0], [0, 0, -1]]
    if "axis_angle" in entry:
        a = entry["axis_angle"]
        n = math.sqrt(sum(x * x for x in a["axis"]))
        m = rodrigues([x / n * math.radians(a["degrees"]) for x in a["axis"]])
        return [[m[0][j], m[1][j], m[2][j]] for j in range(3)]
    return [[1, 0, 0], [0, 1, 0], [0, 0, 1]]


def spec_plates(spec_file: pathlib.Path) -> list[dict]:
    spec = tomllib.loads(spec_file.read_text())
    return [{"name": p["name"], "size": p["size"], "offset": p["offset"], "axes": axes_of(p)}
            for p in spec.get("plate", [])]


def spec_beams(spec_file: pathlib.Path) -> list[dict]:
    spec = tomllib.loads(spec_file.read_text())
    return [{"name": b["name"], "root": b["root"], "length": b["length"], "axes": axes_of(b),
             "tip": b.get("tip_mass", 0) > 0 or b.get("tip_inertia", 0) > 0}
            for b in spec.get("beam", [])]


def beam_points(beam: dict, nodes: int, w: list[float] | None = None) -> list[list[float]]:
    """r0(s) = r_b + s e'_1 at s = k l / (nodes - 1), plus w_2 e'_2 + w_3 e'_3 (w: w_2 at the
    nodes, then w_3, in length units)."""
    e1, e2, e3 = beam["axes"]
    out = []
    for k in range(nodes):
        s = beam["length"] * k / (nodes - 1)
        w2, w3 = (w[k], w[nodes + k]) if w else (0.0, 0.0)
        out.append([beam["root"][i] + s * e1[i] + w2 * e2[i] + w3 * e3[i] for i in range(3)])
    return out


def point(plate: dict, x1: float, x2: float) -> list[float]:
    """r0 = R (d + (x1, x2, 0)), R's columns the axes."""
    local = [plate["offset"][0] + x1, plate["offset"][1] + x2, plate["offset"][2]]
    return [sum(plate["axes"][j][i] * local[j] for j in range(3)) for i in range(3)]


def pixel_of(status: dict, p: list[float]) -> tuple[int, int]:
    cam, box = status["camera"], status["canvas"]
    dot = lambda a, b: sum(x * y for x, y in zip(a, b))
    x = box["left"] + cam["centre"][0] + cam["scale"] * dot(p, cam["right"])
    y = box["top"] + cam["centre"][1] - cam["scale"] * dot(p, cam["up"])
    return round(x), round(y)


def canvas_pixel(status: dict, p: list[float]) -> tuple[float, float]:
    """The canvas position (not rounded, without the canvas's place in the page) of p."""
    cam = status["camera"]
    dot = lambda a, b: sum(x * y for x, y in zip(a, b))
    return cam["centre"][0] + cam["scale"] * dot(p, cam["right"]), cam["centre"][1] - cam["scale"] * dot(p, cam["up"])


def hex_colour(text: str) -> tuple[int, int, int]:
    return tuple(int(text[i:i + 2], 16) for i in (1, 3, 5))


def shaded(pixel, colour, low=0.6) -> bool:
    """The pixel is `colour` times a shading factor in [low, 1]."""
    f = sum(p * c for p, c in zip(pixel, colour)) / sum(c * c for c in colour)
    return low <= f <= 1.05 and all(abs(p - f * c) <= 24 for p, c in zip(pixel, colour))


def near(image: Image.Image, xy, test, radius=3) -> bool:
    x0, y0 = xy
    for dx in range(-radius, radius + 1):
        for dy in range(-radius, radius + 1):
            x, y = x0 + dx, y0 + dy
            if 0 <= x < image.width and 0 <= y < image.height and test(image.getpixel((x, y))):
                return True
    return False


def cell_centres(plate_data: dict):
    """(i, j, x1, x2) of every cell of the page's mesh."""
    c1, c2 = plate_data["cells"]
    l1, l2 = plate_data["size"]
    for i in range(c1):
        for j in range(c2):
            yield i, j, (i + 0.5) * l1 / c1, (j + 0.5) * l2 / c2


def fraction(hits: int, total: int) -> str:
    return f"{hits}/{total}"


def rotate(g: list[float], p: list[float]) -> list[float]:
    return [sum(g[3 * i + j] * p[j] for j in range(3)) for i in range(3)]


def check_undeformed(name, status, image, data, plates, axes=tuple(AXIS_COLOURS)):
    if status["view"] != "geometry":
        fail(f"{name}: the initial view is {status['view']}, not the undeformed vehicle")
    if abs(status["camera"]["azimuth"] - math.radians(30)) > 1e-9 or \
            abs(status["camera"]["elevation"] - math.radians(25)) > 1e-9:
        fail(f"{name}: the default camera moved: {status['camera']}")
    for plate, pd in zip(plates, data["spec"]["plates"]):
        colour = hex_colour(pd["colour"])
        cells = list(cell_centres(pd))
        hits = sum(shaded(image.getpixel(pixel_of(status, point(plate, x1, x2))), colour)
                   for _, _, x1, x2 in cells)
        # Labels, arrows and plates in front may cover a few cells.
        if hits < 0.8 * len(cells):
            fail(f"{name}: only {fraction(hits, len(cells))} cells of {plate['name']} show its colour {pd['colour']}")
        print(f"  {name}: {plate['name']}: {fraction(hits, len(cells))} cells in its colour")
    reach = data["spec"]["reach"]
    for axis in axes:
        colour = AXIS_COLOURS[axis]
        e = [0.0, 0.0, 0.0]
        e["e1 e2 e3".split().index(axis)] = 0.3 * reach
        if not near(image, pixel_of(status, e), lambda px: shaded(px, colour, 0.0) or max(abs(a - b) for a, b in zip(px, colour)) < 40):
            fail(f"{name}: body axis {axis} is not drawn at {pixel_of(status, e)}")
    print(f"  {name}: body axes {', '.join(axes)} in place")


def check_reflection(name, status, image, data, plates):
    """The paper's plate 2 (axes -Id) on the -e2 side; where it would be unreflected, plate 1."""
    o = pixel_of(status, [0, 0, 0])
    p1, p2 = plates[0], plates[1]
    c1, c2 = (hex_colour(pd["colour"]) for pd in data["spec"]["plates"][:2])
    centre2 = point(p2, p2["size"][0] / 2, p2["size"][1] / 2)
    if not centre2[1] < 0:
        fail(f"{name}: plate-2's centre from the spec is {centre2}, expected on the -e2 side")
    x2, _ = pixel_of(status, centre2)
    if not x2 < o[0]:
        fail(f"{name}: plate-2 is expected left of O in the default view")
    if not shaded(image.getpixel(pixel_of(status, centre2)), c2):
        fail(f"{name}: the reflected plate-2 is not drawn at {pixel_of(status, centre2)} (left of O)")
    unreflected = [-x for x in centre2]
    if not shaded(image.getpixel(pixel_of(status, unreflected)), c1):
        fail(f"{name}: at {pixel_of(status, unreflected)} (plate-2 without its reflection) plate-1 is expected")
    print(f"  {name}: the reflected plate-2 lies on the -e2 side (left of O), plate-1 on the +e2 side")


def is_red(px):
    return px[0] > px[2] + 25


def is_blue(px):
    return px[2] > px[0] + 25


def check_mode(name, status, image, data, plates, number):
    if status["view"] != "mode" or status["mode"] != number:
        fail(f"{name}: expected mode {number} shown, the page shows {status['view']} {status['mode']}")
    mode = next(m for m in data["modes"]["shown"] if m["number"] == number)
    largest = max(math.hypot(re, im) for d in mode["deflections"]
                  for re, im in zip(d["re"], d["im"] or [0] * len(d["re"])))
    checked = 0
    for plate, pd, d in zip(plates, data["spec"]["plates"], mode["deflections"]):
        c2 = pd["cells"][1]
        hits = total = 0
        for i, j, x1, x2 in cell_centres(pd):
            nodes = [i * (c2 + 1) + j, (i + 1) * (c2 + 1) + j, (i + 1) * (c2 + 1) + j + 1, i * (c2 + 1) + j + 1]
            u = sum(d["re"][k] for k in nodes) / 4 / largest
            if abs(u) < 0.4:
                continue
            total += 1
            px = image.getpixel(pixel_of(status, point(plate, x1, x2)))
            hits += is_red(px) if u > 0 else is_blue(px)
        if total:
            if hits < 0.8 * total:
                fail(f"{name}: mode {number}: only {fraction(hits, total)} strongly deflected cells of "
                     f"{plate['name']} have the colour of their sign")
            print(f"  {name}: mode {number}: {plate['name']}: {fraction(hits, total)} deflected cells red/blue by sign")
            checked += 1
    if not checked:
        fail(f"{name}: mode {number} deflects no plate")


def check_motion_start(name, status, image, data, plates):
    if status["view"] != "motion" or status["time"] != 0:
        fail(f"{name}: expected the motion at t = 0, the page shows {status['view']} at {status['time']}")
    g = data["motion"]["attitudes"][0]
    grey = (221, 221, 221)
    for plate, pd in zip(plates, data["spec"]["plates"]):
        cells = list(cell_centres(pd))
        hits = sum(shaded(image.getpixel(pixel_of(status, rotate(g, point(plate, x1, x2)))), grey, 0.8)
                   for _, _, x1, x2 in cells)
        if hits < 0.7 * len(cells):
            fail(f"{name}: motion at t = 0: only {fraction(hits, len(cells))} cells of {plate['name']} where G(0) r0 puts them")
        print(f"  {name}: motion at t = 0: {plate['name']}: {fraction(hits, len(cells))} cells at G(0) r0")
    for box in status["plots"]:
        line = sum(1 for x in range(int(box["left"]), int(box["left"] + box["width"]))
                   for y in range(int(box["top"]), int(box["top"] + box["height"]))
                   if max(abs(a - b) for a, b in zip(image.getpixel((x, y)), PLOT_LINE)) < 40)
        if line < 100:
            fail(f"{name}: a plot shows no curve ({line} pixels of its line colour)")
    print(f"  {name}: ||X(t)|| and V(t) plotted")


def check_beam_nodes(name, status, data, beams, expected, what):
    """The page drew every beam's segments and put its nodes at `expected` (body points)."""
    spec_beams_data = data["spec"]["beams"]
    segments = sum(b["nodes"] - 1 for b in spec_beams_data)
    if status.get("beam_segments") != segments:
        fail(f"{name}: {what}: {status.get('beam_segments')} beam segments drawn, expected {segments}")
    drawn = status["beam_nodes"]
    if len(drawn) != len(beams):
        fail(f"{name}: {what}: {len(drawn)} beams drawn, the spec has {len(beams)}")
    worst = 0.0
    for beam, nodes, points in zip(beams, drawn, expected):
        if len(nodes) != len(points):
            fail(f"{name}: {what}: {beam['name']} has {len(nodes)} nodes drawn, expected {len(points)}")
        for k, (xy, p) in enumerate(zip(nodes, points)):
            x, y = canvas_pixel(status, p)
            error = math.hypot(xy[0] - x, xy[1] - y)
            worst = max(worst, error)
            if error > 1.0:
                fail(f"{name}: {what}: node {k} of {beam['name']} drawn at {xy}, expected ({x:.1f}, {y:.1f})")
    print(f"  {name}: {what}: {segments} beam segments, every node within {worst:.2f} px of its place")


def check_beam_colour(name, status, image, data, beams, what):
    """The screenshot shows each beam's colour at (most of) its drawn nodes."""
    box = status["canvas"]
    for beam, bd, nodes in zip(beams, data["spec"]["beams"], status["beam_nodes"]):
        colour = hex_colour(bd["colour"])
        hits = sum(near(image, (round(box["left"] + x), round(box["top"] + y)),
                        lambda px: shaded(px, colour, 0.8), radius=1)
                   for x, y in nodes)
        # The body, axes, arrows and labels in front may cover a few nodes.
        if hits < 0.7 * len(nodes):
            fail(f"{name}: {what}: only {fraction(hits, len(nodes))} nodes of {beam['name']} show its colour {bd['colour']}")
        print(f"  {name}: {what}: {beam['name']}: {fraction(hits, len(nodes))} nodes in its colour {bd['colour']}")


def mode_beam_points(data, beams, number, amplitude):
    """Body points of the beams' nodes in mode `number` at phase 0: exp([a reach Re theta]x)
    (r0 + w_2 e'_2 + w_3 e'_3), w = a reach Re(shape) / QUANTUM."""
    mode = next(m for m in data["modes"]["shown"] if m["number"] == number)
    size = amplitude * data["spec"]["reach"]
    g = rodrigues([size * t[0] for t in mode["theta"]])
    out = []
    for beam, bd, d in zip(beams, data["spec"]["beams"], mode["beams"]):
        w = [size * x / QUANTUM for x in d["re"]]
        out.append([[sum(g[i][j] * p[j] for j in range(3)) for i in range(3)]
                    for p in beam_points(beam, bd["nodes"], w)])
    return out


def check_beams(browser: str, xtask: str, work: pathlib.Path) -> None:
    """boom-craft: the beams drawn where the spec puts them, a beam mode and the motion move them."""
    spec_name, model = "boom-craft", "boom_craft"
    spec_file = ROOT / "model-spec" / f"{spec_name}.toml"
    run_view(xtask, spec_file, work, "--simulate")
    page = work / f"{model}.html"
    data = page_data(page)
    plates, beams = spec_plates(spec_file), spec_beams(spec_file)
    if [b["name"] for b in data["spec"]["beams"]] != [b["name"] for b in beams]:
        fail(f"{spec_name}: the page's beams {data['spec']['beams']} are not the spec's {beams}")
    for beam, bd in zip(beams, data["spec"]["beams"]):
        if (bd["tip"] is not None) != beam["tip"]:
            fail(f"{spec_name}: {beam['name']}: tip body {bd['tip']} in the page, the spec says {beam['tip']}")
    tips = [math.sqrt(sum(x * x for x in beam_points(b, 2)[1])) for b in beams]
    if data["spec"]["reach"] < max(tips) - 1e-12:
        fail(f"{spec_name}: reach {data['spec']['reach']} does not include the beam tips ({tips})")

    status, image = open_page(browser, work, page, "", work / f"{model}-initial.png")
    check_undeformed(spec_name, status, image, data, plates)
    undeformed = [beam_points(b, bd["nodes"]) for b, bd in zip(beams, data["spec"]["beams"])]
    check_beam_nodes(spec_name, status, data, beams, undeformed, "undeformed")
    check_beam_colour(spec_name, status, image, data, beams, "undeformed")

    # The first shown mode mostly of boom-1's first bending mode along e'_2.
    label = f"{beams[0]['name']} (e2) 1"
    number = next((m["number"] for m in data["modes"]["shown"]
                   if any(c == label and s >= 0.5 for c, s in m["participation"])), None)
    if number is None:
        fail(f"{spec_name}: no shown mode has `{label}` as its main coordinate")
    status, flat = open_page(browser, work, page, f"#mode={number}&phase=0&amplitude=0",
                             work / f"{model}-beam-mode-flat.png")
    check_beam_nodes(spec_name, status, data, beams, mode_beam_points(data, beams, number, 0.0),
                     f"mode {number} ({label}) at amplitude 0")
    status, deformed = open_page(browser, work, page, f"#mode={number}&phase=0",
                                 work / f"{model}-beam-mode.png")
    moved = mode_beam_points(data, beams, number, 0.15)
    check_beam_nodes(spec_name, status, data, beams, moved, f"mode {number} ({label})")
    check_beam_colour(spec_name, status, deformed, data, beams, f"mode {number} ({label})")
    tip = status["beam_nodes"][0][-1]
    rest = canvas_pixel(status, undeformed[0][-1])
    shift = math.hypot(tip[0] - rest[0], tip[1] - rest[1])
    if shift < 10:
        fail(f"{spec_name}: mode {number} ({label}) moves the tip of {beams[0]['name']} by only {shift:.1f} px")
    changed = differing_pixels(flat, deformed, status["canvas"])
    if changed < 100:
        fail(f"{spec_name}: mode {number} at the default amplitude looks like amplitude 0 ({changed} pixels differ)")
    print(f"  {spec_name}: mode {number} ({label}) moves the tip of {beams[0]['name']} by {shift:.1f} px "
          f"({changed} sampled pixels differ from amplitude 0)")

    # The motion at the frame of the largest beam deflection (a frame's own time: no
    # interpolation), drawn at G (r0 + w) of that frame.
    m = data["motion"]
    frame = max(range(len(m["times"]) - 1), key=lambda i: max(abs(x) for b in m["beams"][i] for x in b))
    t = m["times"][frame]
    status, image = open_page(browser, work, page, f"#time={t!r}", work / f"{model}-motion.png")
    if status["view"] != "motion" or status["time"] != t:
        fail(f"{spec_name}: expected the motion at t = {t}, the page shows {status['view']} at {status['time']}")
    g = m["attitudes"][frame]
    size = 0.15 * data["spec"]["reach"]  # the largest deflection, at the default scale
    expected = []
    for beam, bd, w in zip(beams, data["spec"]["beams"], m["beams"][frame]):
        points = beam_points(beam, bd["nodes"], [size * x / QUANTUM for x in w])
        expected.append([rotate(g, p) for p in points])
    check_beam_nodes(spec_name, status, data, beams, expected, f"motion at t = {t}")
    check_beam_colour(spec_name, status, image, data, beams, f"motion at t = {t}")


def check_beams_without_plates(browser: str, xtask: str, work: pathlib.Path) -> None:
    """boom-array (four beams, no plate): the page works without plates, the beams in place."""
    spec_file = ROOT / "model-spec" / "boom-array.toml"
    run_view(xtask, spec_file, work)
    page = work / "boom_array.html"
    data = page_data(page)
    beams = spec_beams(spec_file)
    status, image = open_page(browser, work, page, "", work / "boom_array-initial.png")
    expected = [beam_points(b, bd["nodes"]) for b, bd in zip(beams, data["spec"]["beams"])]
    check_beam_nodes("boom-array", status, data, beams, expected, "undeformed")
    check_beam_colour("boom-array", status, image, data, beams, "undeformed")
    farthest = max(math.sqrt(sum(x * x for x in points[-1])) for points in expected)
    if abs(data["spec"]["reach"] - farthest) > 1e-12:
        fail(f"boom-array: reach {data['spec']['reach']}, the farthest beam tip is at {farthest}")
    print(f"  boom-array: reach {data['spec']['reach']} = the farthest beam tip")


def spec_modals(spec_file: pathlib.Path) -> list[dict]:
    """Each [[modal]] appendage of the spec with its mass and centre of mass from its data
    file: m from the translational block, `c - A` from the coupling block `M_tr = -m [c - A]x`
    (rows T1 T2 T3, columns R1 R2 R3), converted to SI, and c = A + R (c - A)."""
    spec = tomllib.loads(spec_file.read_text())
    out = []
    for a in spec.get("modal", []):
        data = tomllib.loads((spec_file.parent / a["data"]).read_text())
        cl, cm = LENGTH_UNITS[data["units"]["length"]], MASS_UNITS[data["units"]["mass"]]
        all_ = data["mass"]["all"]
        m = (all_[0][0] + all_[1][1] + all_[2][2]) / 3
        # -m [d]x has (T2,R3) = m d1, (T3,R1) = m d2, (T1,R2) = m d3, and the negatives mirrored.
        d = [(all_[1][5] - all_[2][4]) / (2 * m), (all_[2][3] - all_[0][5]) / (2 * m),
             (all_[0][4] - all_[1][3]) / (2 * m)]
        d = [x * cl for x in d]
        axes = axes_of(a)
        centre = [a["attach"][i] + sum(axes[j][i] * d[j] for j in range(3)) for i in range(3)]
        out.append({"name": a["name"], "attach": a["attach"], "axes": axes, "mass": m * cm,
                    "centre": centre, "offset": d})
    return out


def determinant(axes: list[list[float]]) -> float:
    a, b, c = axes
    return (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))


def close(a, b, tolerance=1e-9) -> bool:
    return all(abs(x - y) <= tolerance * max(1.0, abs(y)) for x, y in zip(a, b))


def is_colour(colour, tolerance=30):
    return lambda px: max(abs(p - c) for p, c in zip(px, colour)) <= tolerance


def check_modal_data(name, data, modals):
    """The page's JSON: each modal appendage's name, A, R, det R, m and c as the spec and its
    data file give them; the length unit reaches A and c."""
    page = data["spec"].get("modals", [])
    if [a["name"] for a in page] != [a["name"] for a in modals]:
        fail(f"{name}: the page's modal appendages {[a['name'] for a in page]} are not the spec's "
             f"{[a['name'] for a in modals]}")
    for a, pa in zip(modals, page):
        rotation = [[a["axes"][j][i] for j in range(3)] for i in range(3)]
        checks = {
            "attach": pa["attach"] == a["attach"],
            "rotation": all(close(r, w, 1e-15) for r, w in zip(pa["rotation"], rotation)),
            "determinant": pa["determinant"] == round(determinant(a["axes"])),
            "mass": close([pa["mass"]], [a["mass"]], 1e-12),
            "centre": close(pa["centre"], a["centre"], 1e-12),
            "offset": close(pa["offset"], a["offset"], 1e-12),
        }
        wrong = [k for k, good in checks.items() if not good]
        if wrong:
            fail(f"{name}: {a['name']}: the page's {', '.join(wrong)} differ from the spec's: {pa}, expected {a}")
        for what in ("attach", "centre"):
            if data["spec"]["reach"] < math.sqrt(sum(x * x for x in a[what])) - 1e-12:
                fail(f"{name}: reach {data['spec']['reach']} does not include {a['name']}'s {what} {a[what]}")
        print(f"  {name}: {a['name']}: A = {a['attach']}, det R = {pa['determinant']}, m = {a['mass']:.6g}, "
              f"c = ({', '.join(f'{x:.6g}' for x in a['centre'])}) in the page's data")


def check_modal_points(name, status, modals, expected, what):
    """The page drew A and c of each modal appendage at the projections of `expected` (body
    points, (A, c) per appendage)."""
    drawn = status.get("modal_points", [])
    if len(drawn) != len(modals):
        fail(f"{name}: {what}: {len(drawn)} modal appendages drawn, the spec has {len(modals)}")
    worst = 0.0
    for a, d, (attach, centre) in zip(modals, drawn, expected):
        for key, p in (("attach", attach), ("centre", centre)):
            x, y = canvas_pixel(status, p)
            error = math.hypot(d[key][0] - x, d[key][1] - y)
            worst = max(worst, error)
            if error > 1.0:
                fail(f"{name}: {what}: {a['name']}'s {key} drawn at {d[key]}, expected ({x:.1f}, {y:.1f})")
    print(f"  {name}: {what}: A and c of every modal appendage within {worst:.2f} px of their place")


def check_modal_pixels(name, status, image, data, modals, expected, what, attitude=None):
    """The square marker (its centre and four inner corners) and the disc in the appendage's
    colour at A and c (`expected`, body points), and the FE axes not along A -> c in their
    colours from A along `G R e_j` (G the attitude, row-major; the identity if None)."""
    reach = data["spec"]["reach"]
    for a, pa, (attach, centre) in zip(modals, data["spec"]["modals"], expected):
        colour = is_colour(hex_colour(pa["colour"]))
        ax, ay = pixel_of(status, attach)
        marker = [(ax + dx, ay + dy) for dx, dy in ((0, 0), (-3, -3), (3, -3), (-3, 3), (3, 3))]
        missing = [xy for xy in marker if not colour(image.getpixel(xy))]
        if missing:
            fail(f"{name}: {what}: the marker of {a['name']} at A {(ax, ay)} is not drawn in its colour "
                 f"{pa['colour']} at {missing}: {[image.getpixel(xy) for xy in missing]}")
        if not near(image, pixel_of(status, centre), colour, radius=1):
            fail(f"{name}: {what}: no disc of {a['name']} at c {pixel_of(status, centre)}")
        along = [c - x for c, x in zip(centre, attach)]
        length = math.sqrt(sum(x * x for x in along)) or 1.0
        axes_drawn = []
        for j, axis in enumerate(a["axes"]):
            shown_axis = rotate(attitude, axis) if attitude else axis
            if abs(sum(u * v for u, v in zip(shown_axis, along))) > 0.9 * length:
                continue  # under the line to c
            xy = pixel_of(status, [x + 0.1 * reach * u for x, u in zip(attach, shown_axis)])
            if math.hypot(xy[0] - ax, xy[1] - ay) < 12:
                continue  # seen end-on
            if not near(image, xy, is_colour(FE_AXIS_COLOURS[j], 40), radius=2):
                fail(f"{name}: {what}: the FE axis {'xyz'[j]} of {a['name']} is not drawn at {xy} "
                     f"(A + 0.1 reach R e_{j + 1})")
            axes_drawn.append("xyz"[j])
        if not axes_drawn:
            fail(f"{name}: {what}: no FE axis of {a['name']} could be checked")
        print(f"  {name}: {what}: {a['name']}: marker at A, disc at c, FE axes {' '.join(axes_drawn)} "
              f"along R e_j, in their colours")


def check_modal(browser: str, xtask: str, work: pathlib.Path) -> None:
    """fe-array: the mast from modal data drawn at A with its frame, its centre of mass, its
    modes labelled as analyze labels them, rigid in the modes and the motion; mirrored too."""
    spec_name, model = "fe-array", "fe_array"
    spec_file = ROOT / "model-spec" / f"{spec_name}.toml"
    # The oracle's engine: the motion is the view's concern here, not the generated code's.
    run_view(xtask, spec_file, work, "--simulate", "--engine", "interp")
    page = work / f"{model}.html"
    data = page_data(page)
    plates, modals = spec_plates(spec_file), spec_modals(spec_file)
    check_modal_data(spec_name, data, modals)
    status, image = open_page(browser, work, page, "", work / f"{model}-initial.png")
    # The mast stands on e3 and covers that axis.
    check_undeformed(spec_name, status, image, data, plates, ("e1",))
    at_rest = [(a["attach"], a["centre"]) for a in modals]
    check_modal_points(spec_name, status, modals, at_rest, "undeformed")
    check_modal_pixels(spec_name, status, image, data, modals, at_rest, "undeformed")

    # The labels of analyze, in the data and in the page's mode table; the legend's caveat.
    run = subprocess.run([xtask, "analyze", "--spec", str(spec_file), "--json"], cwd=ROOT,
                         capture_output=True, text=True)
    if run.returncode != 0:
        fail(f"xtask analyze --spec {spec_file} --json: exit {run.returncode}\n{run.stderr}")
    analysis = json.loads(run.stdout)["eigenvalues"]
    for m in data["modes"]["shown"]:
        if m["label"] != analysis[m["number"] - 1]["mode"]:
            fail(f"{spec_name}: mode {m['number']} is labelled `{m['label']}`, analyze says "
                 f"`{analysis[m['number'] - 1]['mode']}`")
    mast = modals[0]["name"]
    labels = [m["label"] for m in data["modes"]["shown"] if f"{mast} mode " in m["label"]]
    if not labels:
        fail(f"{spec_name}: no mode label names `{mast} mode k`")
    dom = chromium(browser, work / "profile-dom", ["--dump-dom", page.resolve().as_uri()]).stdout
    if f'<td class="label">{labels[0]}</td>' not in dom:
        fail(f"{spec_name}: the mode table has no row labelled `{labels[0]}`")
    if f"{mast}: modal data" not in dom or "the data give no mode shapes" not in dom:
        fail(f"{spec_name}: the legend does not describe {mast} as rigid (no mode shapes in its data)")
    print(f"  {spec_name}: mode labels as analyze's ({len(labels)} name `{mast} mode k`, e.g. `{labels[0]}` "
          "in the table); the legend says its elastic motion is not drawn")

    # The mode with the largest body rotation, at phase 0: A and c at exp([theta]x) of theirs.
    size = 0.15 * data["spec"]["reach"]
    mode = max(data["modes"]["shown"], key=lambda m: math.sqrt(sum(t[0] ** 2 for t in m["theta"])))
    g = rodrigues([size * t[0] for t in mode["theta"]])
    flat = [x for row in g for x in row]
    turned = [(rotate(flat, a), rotate(flat, c)) for a, c in at_rest]
    status, image = open_page(browser, work, page, f"#mode={mode['number']}&phase=0", work / f"{model}-mode.png")
    check_modal_points(spec_name, status, modals, turned, f"mode {mode['number']}")
    check_modal_pixels(spec_name, status, image, data, modals, turned, f"mode {mode['number']}", flat)
    moved = math.hypot(*(p - q for p, q in zip(canvas_pixel(status, turned[0][1]), canvas_pixel(status, at_rest[0][1]))))
    if moved < 5:
        fail(f"{spec_name}: mode {mode['number']} turns {mast}'s centre of mass by only {moved:.1f} px")
    print(f"  {spec_name}: mode {mode['number']} turns {mast} rigidly with the body ({moved:.1f} px at c)")

    # The frame of the motion farthest from the initial attitude: A and c at G of theirs.
    m = data["motion"]
    first = m["attitudes"][0]
    frame = max(range(len(m["times"])), key=lambda i: sum((x - y) ** 2 for x, y in zip(m["attitudes"][i], first)))
    t = m["times"][frame]
    g = m["attitudes"][frame]
    status, image = open_page(browser, work, page, f"#time={t!r}", work / f"{model}-motion.png")
    if status["view"] != "motion" or status["time"] != t:
        fail(f"{spec_name}: expected the motion at t = {t}, the page shows {status['view']} at {status['time']}")
    check_modal_points(spec_name, status, modals, [(rotate(g, a), rotate(g, c)) for a, c in at_rest],
                       f"motion at t = {t}")

    # A mirrored FE frame: the FE x axis reversed hangs the mast below A.
    mirrored_dir = work / "mirrored"
    mirrored_dir.mkdir()
    text = spec_file.read_text()
    axes_line = "axes = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]"
    if text.count(axes_line) != 1:
        fail(f"{spec_file}: the mast's axes line `{axes_line}` is not in the spec once")
    text = text.replace(axes_line, "axes = [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]")
    text = text.replace(f'name = "{model}"', 'name = "fe_array_mirrored"')
    mirrored_spec = mirrored_dir / "fe-array-mirrored.toml"
    mirrored_spec.write_text(text)
    for entry in tomllib.loads(text).get("modal", []):
        shutil.copy(spec_file.parent / entry["data"], mirrored_dir / entry["data"])
    run_view(xtask, mirrored_spec, work)
    page = work / "fe_array_mirrored.html"
    data = page_data(page)
    mirrored = spec_modals(mirrored_spec)
    check_modal_data("fe-array mirrored", data, mirrored)
    if data["spec"]["modals"][0]["determinant"] != -1:
        fail(f"fe-array mirrored: det R = {data['spec']['modals'][0]['determinant']}, expected -1")
    a = mirrored[0]
    if not a["centre"][2] < a["attach"][2]:
        fail(f"fe-array mirrored: the centre {a['centre']} is expected below A {a['attach']}")
    status, image = open_page(browser, work, page, "", work / "fe_array_mirrored-initial.png")
    points = [(b["attach"], b["centre"]) for b in mirrored]
    check_modal_points("fe-array mirrored", status, mirrored, points, "undeformed")
    check_modal_pixels("fe-array mirrored", status, image, data, mirrored, points, "undeformed")
    unmirrored = pixel_of(status, modals[0]["centre"])
    if near(image, unmirrored, is_colour(hex_colour(data["spec"]["modals"][0]["colour"])), radius=2):
        fail(f"fe-array mirrored: {mast} is drawn at {unmirrored}, where its centre would be without the reflection")
    print(f"  fe-array mirrored: det R = -1 hangs {mast} below A; nothing of it where the unmirrored c is")


def check_large_model(browser: str, xtask: str, work: pathlib.Path) -> None:
    """four-plates (N = 4096): the page stays small and a frame of a mode draws quickly."""
    spec_file = ROOT / "model-spec" / "four-plates.toml"
    run_view(xtask, spec_file, work)
    page = work / "four_plates.html"
    size = page.stat().st_size
    if size >= 2 << 20:
        fail(f"four-plates: the page has {size} bytes, more than 2 MB")
    data = page_data(page)
    number = data["modes"]["shown"][0]["number"]
    status, _ = open_page(browser, work, page, f"#mode={number}&phase=0.1&frames=20",
                          work / "four_plates-mode.png")
    if status["view"] != "mode" or status["mode"] != number:
        fail(f"four-plates: expected mode {number}, the page shows {status['view']} {status['mode']}")
    if status["draw_ms"] > SMOOTH_FRAME_MS:
        fail(f"four-plates: a frame of mode {number} took {status['draw_ms']:.1f} ms to draw")
    print(f"  four-plates: {size} bytes, a frame of mode {number} drawn in {status['draw_ms']:.1f} ms "
          "(mean of 20)")


def differing_pixels(a: Image.Image, b: Image.Image, box) -> int:
    count = 0
    for x in range(int(box["left"]), int(box["left"] + box["width"]), 2):
        for y in range(int(box["top"]), int(box["top"] + box["height"]), 2):
            if a.getpixel((x, y)) != b.getpixel((x, y)):
                count += 1
    return count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("xtask", help="the xtask binary (target/release/xtask)")
    parser.add_argument("--figure", help="also save the animated mode of mixed-spacecraft here")
    args = parser.parse_args()
    xtask = str(pathlib.Path(args.xtask).resolve())
    browser = chromium_or_skip()
    print(f"browser: {subprocess.run([browser, '--version'], capture_output=True, text=True).stdout.strip()}")
    with tempfile.TemporaryDirectory(prefix="plates-view-") as tmp:
        work = pathlib.Path(tmp)
        for spec_name, model in (("paper", "paper"), ("mixed-spacecraft", "mixed_spacecraft")):
            spec_file = ROOT / "model-spec" / f"{spec_name}.toml"
            run_view(xtask, spec_file, work, "--simulate")
            page = work / f"{model}.html"
            data = page_data(page)
            plates = spec_plates(spec_file)
            status, image = open_page(browser, work, page, "", work / f"{model}-initial.png")
            check_undeformed(spec_name, status, image, data, plates)
            if spec_name == "paper":
                check_reflection(spec_name, status, image, data, plates)
            # The first shown mode with a plate coordinate of at least half its energy.
            number = next(m["number"] for m in data["modes"]["shown"]
                          if any(not c.startswith("body") and s >= 0.5 for c, s in m["participation"]))
            status, flat = open_page(browser, work, page, f"#mode={number}&phase=0&amplitude=0",
                                     work / f"{model}-mode-flat.png")
            check_mode(spec_name, status, flat, data, plates, number)
            shot = work / f"{model}-mode.png"
            status, deformed = open_page(browser, work, page, f"#mode={number}&phase=0", shot)
            changed = differing_pixels(flat, deformed, status["canvas"])
            if changed < 500:
                fail(f"{spec_name}: mode {number} at the default amplitude looks like amplitude 0 ({changed} pixels differ)")
            print(f"  {spec_name}: mode {number} deforms the plates ({changed} sampled pixels differ from amplitude 0)")
            status, image = open_page(browser, work, page, "#time=0", work / f"{model}-motion.png")
            check_motion_start(spec_name, status, image, data, plates)
            if args.figure and spec_name == "mixed-spacecraft":
                # The page down to the plots, without the empty window below.
                boxes = [status["canvas"], *status["plots"]]
                bottom = max(b["top"] + b["height"] for b in boxes) + 8
                deformed.crop((0, 0, WINDOW[0], min(WINDOW[1], round(bottom)))).save(args.figure, optimize=True)
                print(f"saved {args.figure}")
        check_beams(browser, xtask, work)
        check_beams_without_plates(browser, xtask, work)
        check_modal(browser, xtask, work)
        check_large_model(browser, xtask, work)
    print("browser check passed")


if __name__ == "__main__":
    main()
