// undemon-serve's page: depth of an image (colour view and a point cloud turned with the mouse)
// and the trajectory of a sequence or a video. Plain canvas 2D, no library, nothing from outside.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const state = { points: null, yaw: 0.5, pitch: 0.25, zoom: 1.0 };

  function headers(extra) {
    const h = Object.assign({}, extra || {});
    const token = $("token").value.trim();
    if (token) h["Authorization"] = "Bearer " + token;
    return h;
  }

  async function errorText(resp) {
    try { const j = await resp.json(); return resp.status + ": " + j.error; } catch (e) { return "HTTP " + resp.status; }
  }

  function status(id, text, isError) {
    const el = $(id);
    el.textContent = text;
    el.className = "status" + (isError ? " error" : "");
  }

  // .npy (float32, little-endian, C order) -> {data, height, width}
  function parseNpy(buffer) {
    const bytes = new Uint8Array(buffer);
    if (bytes[0] !== 0x93 || String.fromCharCode(...bytes.slice(1, 6)) !== "NUMPY") throw new Error("not an .npy file");
    const major = bytes[6];
    const view = new DataView(buffer);
    const headerLen = major === 1 ? view.getUint16(8, true) : view.getUint32(8, true);
    const start = major === 1 ? 10 : 12;
    const header = new TextDecoder().decode(bytes.slice(start, start + headerLen));
    if (!/'descr':\s*'<f4'/.test(header)) throw new Error("expected float32 depth");
    const shape = /'shape':\s*\((\d+),\s*(\d+)\)/.exec(header);
    const height = +shape[1], width = +shape[2];
    const offset = start + headerLen;
    const data = new Float32Array(buffer.slice(offset, offset + 4 * height * width));
    return { data, height, width };
  }

  function loadImage(blob) {
    return new Promise((resolve, reject) => {
      const img = new Image();
      img.onload = () => resolve(img);
      img.onerror = () => reject(new Error("the browser cannot show this image"));
      img.src = URL.createObjectURL(blob);
    });
  }

  async function depthOf(blob, name) {
    status("depth-status", "computing depth of " + name + " ...");
    document.body.dataset.depthLoaded = "";
    document.body.dataset.cloudPoints = "";
    const type = blob.type || (name.toLowerCase().endsWith(".png") ? "image/png" : "image/jpeg");
    const post = (format) => fetch("/depth?format=" + format, { method: "POST", body: blob,
      headers: headers({ "Content-Type": type }) });
    try {
      const [jpeg, npy] = await Promise.all([post("jpeg"), post("npy")]);
      if (!jpeg.ok) throw new Error(await errorText(jpeg));
      if (!npy.ok) throw new Error(await errorText(npy));
      const img = await loadImage(blob);
      $("input-img").src = img.src;
      const depthImg = $("depth-img");
      depthImg.onload = () => { document.body.dataset.depthLoaded = "1"; };
      depthImg.src = URL.createObjectURL(await jpeg.blob());
      const cam = Object.fromEntries(npy.headers.get("X-Undemon-Camera").split(" ").map((kv) => {
        const [k, v] = kv.split("="); return [k, parseFloat(v)];
      }));
      const depth = parseNpy(await npy.arrayBuffer());
      state.points = makePoints(depth, cam, img);
      drawCloud();
      status("depth-status", name + ": " + depth.width + "x" + depth.height + ", " + state.points.n +
        " points shown; camera fx=" + cam.fx.toFixed(1) + " cx=" + cam.cx.toFixed(1) + " cy=" + cam.cy.toFixed(1));
    } catch (e) {
      status("depth-status", e.message, true);
    }
  }

  // back-project every stride-th pixel: X = (u - cx) Z / fx, Y = (v - cy) Z / fy (camera: x right, y down, z forward)
  function makePoints(depth, cam, img) {
    const { data, width, height } = depth;
    const stride = Math.max(1, Math.round(Math.sqrt(width * height / 40000)));
    const canvas = document.createElement("canvas");
    canvas.width = width; canvas.height = height;
    const ctx = canvas.getContext("2d");
    ctx.drawImage(img, 0, 0, width, height);
    const rgb = ctx.getImageData(0, 0, width, height).data;
    const xyz = [], col = [];
    const zs = [];
    for (let v = 0; v < height; v += stride) {
      for (let u = 0; u < width; u += stride) {
        const z = data[v * width + u];
        if (!(z > 0) || z > 80) continue;
        xyz.push((u - cam.cx) * z / cam.fx, (v - cam.cy) * z / cam.fy, z);
        const i = 4 * (v * width + u);
        col.push(rgb[i], rgb[i + 1], rgb[i + 2]);
        zs.push(z);
      }
    }
    zs.sort((a, b) => a - b);
    const centre = zs.length ? zs[Math.floor(zs.length / 2)] : 10;
    return { xyz: new Float32Array(xyz), col: new Uint8Array(col), n: zs.length, centre };
  }

  function drawCloud() {
    const canvas = $("cloud");
    const ctx = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height;
    const out = ctx.createImageData(W, H);
    const zbuf = new Float32Array(W * H).fill(Infinity);
    const p = state.points;
    if (!p) return;
    const cy = Math.cos(state.yaw), sy = Math.sin(state.yaw), cp = Math.cos(state.pitch), sp = Math.sin(state.pitch);
    const dist = p.centre * 2.2 / state.zoom, f = 0.9 * W;
    let drawn = 0;
    for (let k = 0; k < p.n; k++) {
      let x = p.xyz[3 * k], y = p.xyz[3 * k + 1], z = p.xyz[3 * k + 2] - p.centre;
      const x1 = cy * x - sy * z, z1 = sy * x + cy * z;      // turn about the vertical axis
      const y2 = cp * y - sp * z1, z2 = sp * y + cp * z1;     // then about the horizontal axis
      const depth = z2 + dist;
      if (depth <= 0.1) continue;
      const u = Math.round(W / 2 + f * x1 / depth), v = Math.round(H / 2 + f * y2 / depth);
      for (let dv = 0; dv < 2; dv++) for (let du = 0; du < 2; du++) {
        const uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
        const i = vv * W + uu;
        if (depth >= zbuf[i]) continue;
        zbuf[i] = depth;
        out.data[4 * i] = p.col[3 * k]; out.data[4 * i + 1] = p.col[3 * k + 1];
        out.data[4 * i + 2] = p.col[3 * k + 2]; out.data[4 * i + 3] = 255;
      }
      drawn++;
    }
    ctx.fillStyle = "#111"; ctx.fillRect(0, 0, W, H);
    const tmp = document.createElement("canvas"); tmp.width = W; tmp.height = H;
    tmp.getContext("2d").putImageData(out, 0, 0);
    ctx.drawImage(tmp, 0, 0);
    document.body.dataset.cloudPoints = String(drawn);
  }

  function setUpCloudMouse() {
    const canvas = $("cloud");
    let last = null;
    canvas.addEventListener("mousedown", (e) => { last = [e.clientX, e.clientY]; canvas.style.cursor = "grabbing"; });
    window.addEventListener("mouseup", () => { last = null; canvas.style.cursor = "grab"; });
    window.addEventListener("mousemove", (e) => {
      if (!last || !state.points) return;
      state.yaw += (e.clientX - last[0]) * 0.01;
      state.pitch = Math.max(-1.5, Math.min(1.5, state.pitch + (e.clientY - last[1]) * 0.01));
      last = [e.clientX, e.clientY];
      drawCloud();
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      state.zoom = Math.max(0.2, Math.min(8, state.zoom * (e.deltaY < 0 ? 1.1 : 1 / 1.1)));
      drawCloud();
    }, { passive: false });
  }

  async function trajectoryOf(body, contentType, label) {
    status("odometry-status", "computing the trajectory of " + label + " ...");
    document.body.dataset.trajectoryPoints = "";
    try {
      const resp = await fetch("/odometry", { method: "POST", body,
        headers: headers(contentType ? { "Content-Type": contentType } : {}) });
      if (!resp.ok) throw new Error(await errorText(resp));
      const traj = await resp.json();
      drawTrajectory(traj.poses);
      status("odometry-status", label + ": " + traj.frames + " frames, path length " + traj.path_length_m.toFixed(2) +
        " m (" + traj.timestamps_from + ")");
    } catch (e) {
      status("odometry-status", e.message, true);
    }
  }

  // top view: x right, z forward (metres), equal scales
  function drawTrajectory(poses) {
    const canvas = $("trajectory");
    const ctx = canvas.getContext("2d");
    const W = canvas.width, H = canvas.height, m = 30;
    const xs = poses.map((p) => p[3]), zs = poses.map((p) => p[11]);
    const minX = Math.min(...xs), maxX = Math.max(...xs), minZ = Math.min(...zs), maxZ = Math.max(...zs);
    const span = Math.max(maxX - minX, maxZ - minZ, 1e-3);
    const s = (Math.min(W, H) - 2 * m) / span;
    const px = (x) => m + (x - (minX + maxX) / 2) * s + (W - 2 * m) / 2;
    const pz = (z) => H - m - (z - (minZ + maxZ) / 2) * s - (H - 2 * m) / 2;
    ctx.clearRect(0, 0, W, H);
    ctx.strokeStyle = "#ccc"; ctx.strokeRect(m, m, W - 2 * m, H - 2 * m);
    ctx.fillStyle = "#555"; ctx.font = "12px sans-serif";
    ctx.fillText("x (m) right, z (m) forward; grid side " + span.toFixed(1) + " m", m, m - 8);
    ctx.strokeStyle = "#07c"; ctx.lineWidth = 2; ctx.beginPath();
    poses.forEach((p, i) => (i ? ctx.lineTo(px(p[3]), pz(p[11])) : ctx.moveTo(px(p[3]), pz(p[11]))));
    ctx.stroke();
    ctx.fillStyle = "#0a0"; ctx.beginPath(); ctx.arc(px(xs[0]), pz(zs[0]), 5, 0, 7); ctx.fill();
    ctx.fillStyle = "#c00"; ctx.beginPath(); ctx.arc(px(xs[xs.length - 1]), pz(zs[zs.length - 1]), 5, 0, 7); ctx.fill();
    document.body.dataset.trajectoryPoints = String(poses.length);
  }

  async function sample(name) {
    const resp = await fetch("/samples/" + name, { headers: headers() });
    if (!resp.ok) throw new Error(await errorText(resp));
    return resp.blob();
  }

  function init() {
    setUpCloudMouse();
    $("file").addEventListener("change", (e) => { const f = e.target.files[0]; if (f) depthOf(f, f.name); });
    const drop = $("drop");
    drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
    drop.addEventListener("dragleave", () => drop.classList.remove("over"));
    drop.addEventListener("drop", (e) => {
      e.preventDefault(); drop.classList.remove("over");
      const f = e.dataTransfer.files[0]; if (f) depthOf(f, f.name);
    });
    $("sample-street").addEventListener("click", async () => {
      try { depthOf(await sample("street.jpg"), "street.jpg"); } catch (e) { status("depth-status", e.message, true); }
    });
    $("frames").addEventListener("change", (e) => {
      const files = Array.from(e.target.files).sort((a, b) => a.name.localeCompare(b.name, undefined, { numeric: true }));
      if (!files.length) return;
      const form = new FormData();
      files.forEach((f) => form.append("frames", f, f.name));
      trajectoryOf(form, null, files.length + " frames");
    });
    $("video").addEventListener("change", (e) => {
      const f = e.target.files[0]; if (f) trajectoryOf(f, f.type || "video/mp4", f.name);
    });
    $("sample-sequence").addEventListener("click", async () => {
      try { trajectoryOf(await sample("sequence.mp4"), "video/mp4", "sequence.mp4"); }
      catch (e) { status("odometry-status", e.message, true); }
    });
    document.body.dataset.ready = "1";
  }
  init();
})();
