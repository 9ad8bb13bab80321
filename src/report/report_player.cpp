// The watchable review page's player: the audio, the model and three.js embedded in the page, and
// the script that plays them. Everything is inline (data: URIs, base64 in non-executed script
// elements, blob: URLs made in the page), so the page makes no request and opens from disk.
#include "report/report_player.hpp"

#include <zlib.h>

#include <nlohmann/json.hpp>

#include "promanim/error.hpp"

#include "report/report_text.hpp"
#include "report/threejs_bundle.hpp"

namespace promanim {

std::string report_threejs_version() {
    const auto* bundle = report_assets::three_bundle();
    return bundle ? bundle->version : "";
}

namespace report_page {

namespace {

// What the panel says when this promanim has no three.js to embed.
constexpr const char* kNoThree =
    "3D panel unavailable: this promanim was built without three.js (node_modules/three from package-lock.json: "
    "run scripts/setup.sh, which runs npm ci, then build again).";

// The 3D panel's canvas, in CSS pixels: the whole body on the left, the face on the right.
constexpr int kCanvasWidth = 520;
constexpr int kCanvasHeight = 380;
constexpr int kBodyWidth = 200;

// The model compressed with zlib (RFC 1950, what DecompressionStream("deflate") reads): meshes and
// animation data shrink to about a quarter (the bundled rig's 2.6 MB output to 0.7 MB).
std::string deflated(const std::string& bytes) {
    uLongf size = compressBound(static_cast<uLong>(bytes.size()));
    std::string out(size, '\0');
    if (compress2(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(bytes.data()),
                  static_cast<uLong>(bytes.size()), Z_DEFAULT_COMPRESSION) != Z_OK)
        throw Error(ErrorKind::Internal, "zlib could not compress the review page's model");
    out.resize(size);
    return out;
}

}  // namespace

const char* player_css() {
    return R"(.watch{display:flex;flex-wrap:wrap;gap:12px;align-items:flex-start}
.watch .scroll{flex:1 1 600px;min-width:0}
.viewer{flex:0 0 auto;position:sticky;top:8px;background:#fff;border:1px solid #ddd;padding:6px}
.view{position:relative}
#view3d{display:block;background:#eef1f5}
.view-label{position:absolute;top:4px;font-size:11px;color:#667;pointer-events:none}
#viewer-status{margin:4px 0 0;font-size:12px;color:#666;max-width:520px}
#viewer-status.problem{color:#990000}
.transport{margin-top:6px;display:flex;gap:10px;align-items:center}
#play{min-width:84px;font:inherit;padding:3px 8px}
#clock{font-variant-numeric:tabular-nums}
#playhead{stroke:#d62728;stroke-width:1.6;pointer-events:none}
#timeline{cursor:pointer}
)";
}

std::string player_panel(double duration_s) {
    const bool three = report_assets::three_bundle() != nullptr;
    std::string out = "<div class=\"watch\">\n<div class=\"viewer\" id=\"viewer\">\n<div class=\"view\">";
    out += "<canvas id=\"view3d\" style=\"width:" + std::to_string(kCanvasWidth) + "px;height:" +
           std::to_string(kCanvasHeight) + "px\" data-body-width=\"" + std::to_string(kBodyWidth) + "\"></canvas>";
    out += "<span class=\"view-label\" style=\"left:6px\">body</span><span class=\"view-label\" style=\"left:" +
           std::to_string(kBodyWidth + 6) + "px\">face</span></div>\n";
    out += std::string("<p id=\"viewer-status\"") + (three ? ">loading the 3D panel…" : " class=\"problem\">" + esc(kNoThree)) +
           "</p>\n";
    out += "<div class=\"transport\"><button id=\"play\" type=\"button\">▶ play</button><span id=\"clock\">0.00 / " +
           num(duration_s, 2) + " s</span><label><input type=\"checkbox\" id=\"follow\" checked> follow the playhead</label>"
           "</div>\n</div>\n";
    return out;
}

std::string player_media(const Audio& audio, const ReportModel& model) {
    std::string out = "<audio id=\"audio\" preload=\"auto\" src=\"data:audio/ogg;base64," +
                      base64(encode_report_audio(audio)) + "\"></audio>\n";
    out += "<script type=\"application/octet-stream\" id=\"model\" data-name=\"" + esc(model.name) +
           "\" data-animation=\"" + esc(model.animation_name) + "\" data-forward=\"" + num(model.forward[0], 4) + "," +
           num(model.forward[1], 4) + "," + num(model.forward[2], 4) + "\" data-encoding=\"deflate\">" +
           base64(deflated(model.bytes)) + "</script>\n";
    if (const auto* bundle = report_assets::three_bundle()) {
        nlohmann::json table{{"version", bundle->version}, {"modules", nlohmann::json::array()}};
        for (std::size_t i = 0; i < bundle->count; ++i) {
            const report_assets::EmbeddedModule& m = bundle->modules[i];
            nlohmann::json imports = nlohmann::json::object();
            for (const report_assets::ModuleImport& import : m.imports)
                if (import.specifier) imports[import.specifier] = import.module;
            table["modules"].push_back(
                {{"name", m.name},
                 {"imports", imports},
                 {"gzip", base64(std::string_view(reinterpret_cast<const char*>(m.gzip), m.gzip_size))}});
        }
        // The names and specifiers are three's own file names and the rest is base64: nothing in it
        // can close the script element.
        out += "<script type=\"application/json\" id=\"three-modules\">" + table.dump() + "</script>\n";
    }
    return out;
}

const char* player_script() {
    return R"JS(<script>
"use strict";
// The watchable page: the audio element is the clock. While it plays, each animation frame reads
// audio.currentTime and moves the playhead and the character to it; a pause, a seek or a click on the
// lanes shows that time once. window.promanimReview is for scripts and tests: the audio, the time
// last shown, the 3D panel's state ("loading", "ready", "unavailable") and its three.js objects.
(function () {
  const svg = document.getElementById("timeline");
  const scroller = svg.parentElement;
  const audio = document.getElementById("audio");
  const playButton = document.getElementById("play");
  const clock = document.getElementById("clock");
  const playhead = document.getElementById("playhead");
  const followBox = document.getElementById("follow");
  const status = document.getElementById("viewer-status");
  const duration = Number(svg.dataset.duration), left = Number(svg.dataset.left), plot = Number(svg.dataset.plotWidth);
  const timeToX = function (t) { return left + Math.min(Math.max(t, 0), duration) / duration * plot; };
  const review = { audio: audio, timeToX: timeToX, shownTime: 0, viewer: "loading", reason: "", three: null };
  window.promanimReview = review;
  let viewer = null;
  let looping = false;

  function show(t) {
    const x = timeToX(t);
    playhead.setAttribute("x1", x.toFixed(2));
    playhead.setAttribute("x2", x.toFixed(2));
    const total = Number.isFinite(audio.duration) ? audio.duration : duration;
    clock.textContent = t.toFixed(2) + " / " + total.toFixed(2) + " s";
    if (viewer) viewer.show(t);
    review.shownTime = t;
    return x;
  }
  // While playing, and after a seek, the lanes scroll so the playhead stays in view, a quarter from the left.
  function keepInView(x) {
    if (!followBox.checked) return;
    const scale = svg.getBoundingClientRect().width / svg.viewBox.baseVal.width;
    const px = x * scale;
    if (px < scroller.scrollLeft + left * scale || px > scroller.scrollLeft + scroller.clientWidth - 24)
      scroller.scrollLeft = Math.max(0, px - scroller.clientWidth / 4);
  }
  function frame() {
    keepInView(show(audio.currentTime));
    if (audio.paused || audio.ended) { looping = false; return; }
    requestAnimationFrame(frame);
  }
  audio.addEventListener("play", function () {
    playButton.textContent = "\u275a\u275a pause";
    if (!looping) { looping = true; requestAnimationFrame(frame); }
  });
  audio.addEventListener("pause", function () { playButton.textContent = "\u25b6 play"; show(audio.currentTime); });
  // A seek from outside the lanes (the audio's own controls, a script) may land off screen.
  audio.addEventListener("seeked", function () { keepInView(show(audio.currentTime)); });
  for (const name of ["loadedmetadata", "ended"])
    audio.addEventListener(name, function () { show(audio.currentTime); });
  audio.addEventListener("error", function () { clock.textContent = "this browser cannot play the page's Ogg Vorbis audio"; });
  playButton.addEventListener("click", function () {
    if (audio.paused) audio.play().catch(function (e) { clock.textContent = "cannot play: " + e.message; });
    else audio.pause();
  });
  document.addEventListener("keydown", function (event) {
    if (event.code !== "Space" || event.target.closest("input, button, select, textarea")) return;
    event.preventDefault();
    playButton.click();
  });
  svg.addEventListener("click", function (event) {
    const box = svg.getBoundingClientRect();
    const x = (event.clientX - box.left) * (svg.viewBox.baseVal.width / box.width);
    if (x < left || x > left + plot) return;
    audio.currentTime = (x - left) / plot * duration;
  });

  function unavailable(reason) {
    review.viewer = "unavailable";
    review.reason = reason;
    status.textContent = "3D panel unavailable: " + reason;
    status.classList.add("problem");
  }
  function bytesOf(base64) {
    const text = atob(base64);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    return bytes;
  }
  // Inflates the embedded modules and points each one's imports, as written, at the blob: URLs of
  // the modules before it; then imports three, GLTFLoader and OrbitControls from those.
  async function loadThree(table) {
    const urls = [];
    for (const m of table.modules) {
      const stream = new Blob([bytesOf(m.gzip)]).stream().pipeThrough(new DecompressionStream("gzip"));
      let text = await new Response(stream).text();
      for (const spec of Object.keys(m.imports))
        text = text.split("from '" + spec + "'").join("from '" + urls[m.imports[spec]] + "'");
      urls.push(URL.createObjectURL(new Blob([text], { type: "text/javascript" })));
    }
    const url = function (name) { return urls[table.modules.findIndex(function (m) { return m.name === name; })]; };
    return {
      THREE: await import(url("three.module.js")),
      GLTFLoader: (await import(url("GLTFLoader.js"))).GLTFLoader,
      OrbitControls: (await import(url("OrbitControls.js"))).OrbitControls,
      version: table.version,
    };
  }

  async function startViewer() {
    const modules = document.getElementById("three-modules");
    const modelData = document.getElementById("model");
    if (!modules) {
      review.viewer = "unavailable";
      review.reason = status.textContent;
      return;
    }
    if (typeof DecompressionStream !== "function")
      return unavailable("this browser cannot inflate the embedded three.js (it has no DecompressionStream)");
    if (!document.createElement("canvas").getContext("webgl2"))
      return unavailable("this browser gives the page no WebGL 2");
    const lib = await loadThree(JSON.parse(modules.textContent));
    const THREE = lib.THREE;

    // Only what the page holds is loaded: a URI to anything else (an image a .gltf names) is not.
    const manager = new THREE.LoadingManager();
    const outside = [];
    manager.setURLModifier(function (url) {
      if (/^(data|blob):/.test(url)) return url;
      outside.push(url);
      return "data:,";
    });
    const modelStream = new Blob([bytesOf(modelData.textContent)]).stream().pipeThrough(new DecompressionStream("deflate"));
    const modelBytes = await new Response(modelStream).arrayBuffer();
    const gltf = await new lib.GLTFLoader(manager).parseAsync(modelBytes, "");
    const name = modelData.dataset.animation;
    const clip = gltf.animations.find(function (a) { return a.name === name; });
    if (!clip) return unavailable(modelData.dataset.name + " has no animation named \"" + name + "\"");
    const root = gltf.scene;
    const mixer = new THREE.AnimationMixer(root);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;  // past the clip's end the last pose holds
    action.play();
    mixer.setTime(0);
    root.updateMatrixWorld(true);

    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xeef1f5);
    scene.add(root);
    const box = new THREE.Box3().setFromObject(root);
    const size = box.getSize(new THREE.Vector3()), center = box.getCenter(new THREE.Vector3());
    const height = Math.max(size.y, size.x, size.z, 1e-3);
    const f = modelData.dataset.forward.split(",").map(Number);
    const forward = new THREE.Vector3(f[0], 0, f[2]);
    if (forward.lengthSq() < 1e-6) forward.set(0, 0, 1);
    forward.normalize();
    scene.add(new THREE.HemisphereLight(0xffffff, 0x667080, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.copy(center).addScaledVector(forward, 3 * height).add(new THREE.Vector3(height, 2 * height, 0));
    scene.add(sun);

    const canvas = document.getElementById("view3d");
    const renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true });
    const width = canvas.clientWidth, tall = canvas.clientHeight, bodyWidth = Number(canvas.dataset.bodyWidth);
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setSize(width, tall, false);
    renderer.setScissorTest(true);
    const fov = 30, tanHalf = Math.tan(fov * Math.PI / 360);
    // The whole character, framed with a tenth to spare; the face: the head joint (the first bone
    // named like a head that is not an end or top joint), a little above it, else the box's top.
    const body = new THREE.PerspectiveCamera(fov, bodyWidth / tall, height / 200, height * 50);
    const bodyTarget = center.clone();
    const bodyDistance = Math.max(0.55 * size.y / tanHalf, 0.55 * size.x / (tanHalf * body.aspect)) + size.z / 2;
    body.position.copy(bodyTarget).addScaledVector(forward, bodyDistance);
    body.lookAt(bodyTarget);
    let head = null;
    root.traverse(function (o) {
      if (!head && o.isBone && /head/i.test(o.name) && !/(end|top|tip|nub)/i.test(o.name)) head = o;
    });
    const faceTarget = head ? head.getWorldPosition(new THREE.Vector3()).add(new THREE.Vector3(0, 0.02 * size.y, 0))
                            : new THREE.Vector3(center.x, box.max.y - 0.1 * size.y, center.z);
    const face = new THREE.PerspectiveCamera(fov, (width - bodyWidth) / tall, height / 2000, height * 50);
    const faceDistance = 0.13 * size.y / tanHalf;  // a quarter of the character's height in view
    face.position.copy(faceTarget).addScaledVector(forward, faceDistance);
    face.lookAt(faceTarget);

    function render() {
      renderer.setViewport(0, 0, bodyWidth, tall);
      renderer.setScissor(0, 0, bodyWidth, tall);
      renderer.render(scene, body);
      renderer.setViewport(bodyWidth, 0, width - bodyWidth, tall);
      renderer.setScissor(bodyWidth, 0, width - bodyWidth, tall);
      renderer.render(scene, face);
    }
    // Dragging turns both views together (the face camera keeps the body camera's direction).
    const controls = new lib.OrbitControls(body, canvas);
    controls.target.copy(bodyTarget);
    controls.enablePan = false;
    controls.addEventListener("change", function () {
      const direction = body.position.clone().sub(bodyTarget).normalize();
      face.position.copy(faceTarget).addScaledVector(direction, faceDistance);
      face.lookAt(faceTarget);
      render();
    });
    controls.update();

    viewer = { show: function (t) { mixer.setTime(t); render(); } };
    review.three = { THREE: THREE, root: root, mixer: mixer, clip: clip, renderer: renderer };
    review.viewer = "ready";
    status.classList.remove("problem");
    status.textContent = "three.js " + lib.version + " · " + modelData.dataset.name + ", animation \"" + name +
      "\" · drag to turn, scroll to zoom" +
      (outside.length ? " · " + outside.length + " file(s) the model names outside the page are not shown" : "");
    show(audio.currentTime);
  }
  review.ready = startViewer().catch(function (e) { unavailable("cannot show the model: " + (e && e.message || e)); });
})();
</script>
)JS";
}

}  // namespace report_page

}  // namespace promanim
