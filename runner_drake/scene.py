"""What the Meshcat views add to the robot: a camera that looks from behind
the robot and follows it (the replay and ``runner-drake live``), and a
status label drawn in the scene (``live``).

Meshcat's camera orbits (drag to turn, wheel to zoom) around a target
point. Following the robot means moving the target with the torso and the
camera by the same amount, so the user's turn (the camera's offset from the
target) is kept:

* in a replay (an offline HTML file) a script in the page does it at every
  frame from the torso's recorded pose (:func:`follow_script`);
* in ``live`` Python does it between simulation chunks
  (:class:`FollowCamera`), reading back the user's turn from the page when
  it reports its camera (Meshcat's ``?tracked_camera=on``).
"""

from __future__ import annotations

import base64
import functools
import io
import json
import tempfile
from collections import deque
from pathlib import Path

import numpy as np

#: The camera's offset from its target at the start (m, world): behind the
#: robot (which heads along +x) and above it, looking along +x.
CAMERA_OFFSET = np.array([-1.6, 0.0, 0.45])


def torso_path(built) -> str:
    """The Meshcat path of the torso's geometry drawn by the diagram's
    MeshcatVisualizer (its default prefix ``drake/visualizer``)."""
    name = built.plant.GetModelInstanceName(built.model)
    return f"/drake/visualizer/{name}/torso"


def camera_target(p_torso) -> np.ndarray:
    """The camera's target for a torso at ``p_torso`` (m, world)."""
    return np.asarray(p_torso, float).copy()


def set_camera_behind(meshcat, p_torso, offset=CAMERA_OFFSET) -> None:
    """Puts the camera at ``offset`` from the torso, looking at it."""
    target = camera_target(p_torso)
    meshcat.SetCameraPose(target + offset, target)


# The page's follow loop. Three.js is y-up: the horizontal plane is x, z; the
# target keeps its height so that the view does not bob with the trot.
_FOLLOW_JS = """
<script>
// runner-drake: the camera follows the torso; the user's turn is kept.
(function () {
  const path = %(path)s;
  let frame = 0;
  function follow() {
    frame += 1;
    try {
      if (typeof viewer !== "undefined" && viewer.controls) {
        const node = viewer.scene_tree.find(path);
        const p = node.object.position.clone();
        node.object.getWorldPosition(p);
        const target = viewer.controls.target;
        const dx = p.x - target.x, dz = p.z - target.z;
        if (Math.abs(dx) + Math.abs(dz) > 1e-9) {
          target.x += dx; target.z += dz;
          viewer.camera.position.x += dx; viewer.camera.position.z += dz;
          viewer.set_dirty();
        }
        window.runner_drake_follow = {target: [target.x, target.y, target.z],
                                      torso: [p.x, p.y, p.z], frame: frame};
      }
    } catch (e) {
      console.warn("runner-drake camera follow: " + e);
    }
    requestAnimationFrame(follow);
  }
  requestAnimationFrame(follow);
})();
</script>
"""


def follow_script(path: str) -> str:
    """The script that makes a replay page's camera follow the object at
    Meshcat ``path`` (e.g. :func:`torso_path`)."""
    parts = [p for p in path.split("/") if p]
    return _FOLLOW_JS % {"path": json.dumps(parts)}


def add_follow_script(html: str, path: str) -> str:
    """``html`` (Meshcat's StaticHtml) with :func:`follow_script` before
    its closing body tag."""
    i = html.rfind("</body>")
    if i < 0:
        raise ValueError("not a Meshcat page: no </body>")
    return html[:i] + follow_script(path) + html[i:]


class FollowCamera:
    """The live camera: the target on the torso (its start height kept),
    the camera at the target plus an offset, updated between chunks.

    The offset starts at CAMERA_OFFSET. A page opened with
    ``?tracked_camera=on`` reports its camera pose; a reported position
    that is none of the last positions sent means the user turned the
    camera, and its offset from the target becomes the new offset."""

    def __init__(self, meshcat, height: float, offset=CAMERA_OFFSET):
        self.meshcat = meshcat
        self.height = float(height)
        self.offset = np.array(offset, float)
        self.target = None
        self._sent = deque(maxlen=32)
        self._connections = 0
        self._synced = False

    def _user_offset(self):
        """The offset the user turned the camera to, or None. A page
        reports its camera when it connects, before it has drawn the pose
        sent to it: a report counts as the user's only once the page has
        reported a sent pose (``_synced``; a new connection resets it)."""
        connections = self.meshcat.GetNumActiveConnections()
        if connections != self._connections:
            self._connections, self._synced = connections, False
        X = self.meshcat.GetTrackedCameraPose()
        if X is None or self.target is None:
            return None
        p = X.translation()
        if any(np.linalg.norm(p - s) < 2e-3 for s in self._sent):
            self._synced = True
            return None
        return p - self.target if self._synced else None

    def update(self, p_torso) -> None:
        """Moves target and camera with the torso at ``p_torso`` (m)."""
        user = self._user_offset()
        if user is not None and np.linalg.norm(user) > 0.05:
            self.offset = user
        target = np.array([p_torso[0], p_torso[1], self.height])
        camera = target + self.offset
        self.meshcat.SetCameraPose(camera, target)
        self._sent.append(camera)
        self.target = target


@functools.lru_cache(maxsize=4)
def _font(size: int):
    from PIL import ImageFont
    import matplotlib
    font_file = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    return ImageFont.truetype(str(font_file), size)


def text_png(text: str, height_px: int = 96) -> tuple[bytes, int]:
    """``text`` in white on a dark band ``height_px`` high and as wide as
    the text needs: (PNG bytes, width in pixels). Pillow with matplotlib's
    DejaVu Sans: a few milliseconds, so a redraw does not stall the live
    loop."""
    from PIL import Image, ImageDraw
    font = _font(int(height_px * 0.6))
    left, _, right, _ = font.getbbox(text)
    width_px = int(right - left + height_px)
    image = Image.new("RGB", (width_px, height_px), (30, 30, 36))
    ImageDraw.Draw(image).text((width_px / 2, height_px / 2), text, font=font,
                               fill=(255, 255, 255), anchor="mm")
    buf = io.BytesIO()
    image.save(buf, format="PNG")
    return buf.getvalue(), width_px


def _data_uri(kind: str, data: bytes) -> str:
    return f"data:{kind};base64," + base64.b64encode(data).decode()


def label_gltf(png: bytes, width: float, height: float) -> str:
    """A self-contained glTF (JSON text) of one unlit rectangle ``width``
    x ``height`` (m) showing ``png``, in the world's y-z plane and read
    from -x (from behind the robot). Meshcat turns glTF's y-up into its z-up:
    (x, y, z) in glTF is (x, -z, y) in the world."""
    w, h = width / 2.0, height / 2.0
    # world (0, +w, -h), (0, -w, -h), (0, -w, +h), (0, +w, +h) in glTF axes
    pos = np.array([[0, -h, -w], [0, -h, w], [0, h, w], [0, h, -w]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    blob = pos.tobytes() + uv.tobytes() + idx.tobytes()
    gltf = {
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1},
                                    "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                                "metallicFactor": 0.0,
                                                "roughnessFactor": 1.0},
                       "doubleSided": True, "extensions": {"KHR_materials_unlit": {}}}],
        "extensionsUsed": ["KHR_materials_unlit"],
        "textures": [{"source": 0}],
        "images": [{"uri": _data_uri("image/png", png)}],
        "buffers": [{"byteLength": len(blob),
                     "uri": _data_uri("application/octet-stream", blob)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos.nbytes, "target": 34962},
            {"buffer": 0, "byteOffset": pos.nbytes, "byteLength": uv.nbytes, "target": 34962},
            {"buffer": 0, "byteOffset": pos.nbytes + uv.nbytes, "byteLength": idx.nbytes,
             "target": 34963}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": pos.min(axis=0).tolist(), "max": pos.max(axis=0).tolist()},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    }
    return json.dumps(gltf)


class StatusLabel:
    """A short text in the scene above the robot (a textured rectangle under
    Meshcat ``path``), moved with the torso.

    Each distinct text is one object, drawn once and then shown or hidden:
    Meshcat serves a mesh's texture from its asset store while the page
    loads it, and replacing the object while the page still fetches the
    old texture fails the fetch. At most ``keep`` texts are kept."""

    HEIGHT = 0.09                     # m (the width follows the text)

    def __init__(self, meshcat, path: str = "/live/status", keep: int = 32,
                 above: float = 0.40):
        self.meshcat = meshcat
        self.path = path
        self.above = above            # m above the torso
        self.keep = keep
        self.text = None
        self._dir = Path(tempfile.mkdtemp(prefix="runner_drake_label_"))
        self._objects = {}            # text -> Meshcat path, oldest first
        self._count = 0

    def _draw(self, text: str) -> str:
        from pydrake.geometry import Mesh
        self._count += 1
        path = self._dir / f"status_{self._count}.gltf"
        png, width_px = text_png(text)
        width = self.HEIGHT * width_px / 96
        path.write_text(label_gltf(png, width, self.HEIGHT))
        name = f"{self.path}/{self._count}"
        self.meshcat.SetObject(name, Mesh(str(path)))
        self._objects[text] = name
        while len(self._objects) > self.keep:
            old = next(iter(self._objects))
            self.meshcat.Delete(self._objects.pop(old))
        return name

    def prepare(self, texts) -> None:
        """Draws ``texts`` hidden, ahead of their use: the page loads a new
        label's texture asynchronously, and one drawn ahead shows at once."""
        for text in texts:
            if text not in self._objects and text != self.text:
                self.meshcat.SetProperty(self._draw(text), "visible", False)

    def set(self, text: str) -> None:
        """Shows ``text`` (and hides the previous one)."""
        if text == self.text:
            return
        if text in self._objects:
            name = self._objects.pop(text)
            self._objects[text] = name            # the newest again
            self.meshcat.SetProperty(name, "visible", True)
        else:
            self._draw(text)
        if self.text in self._objects:
            self.meshcat.SetProperty(self._objects[self.text], "visible", False)
        self.text = text

    def move(self, p_torso) -> None:
        from pydrake.math import RigidTransform
        p = np.asarray(p_torso, float)
        self.meshcat.SetTransform(self.path, RigidTransform(
            [p[0], p[1], p[2] + self.above]))
