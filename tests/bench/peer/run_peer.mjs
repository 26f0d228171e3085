// The three.js peer benchmark: the same face rendered by our engine (bench_peer_ours) and by three.js in
// Debian's headless Chromium, same size, MSAA, camera and morph weights per frame, with and without
// readback, interleaved round by round (ours, theirs, ours, theirs, …) so that the machine's drift hits both.
// Prints each round, then medians and the ratio of frames/s with its spread over the rounds.
//
// Usage: node tests/bench/peer/run_peer.mjs --ours build/release/tests/bench/bench_peer_ours
//          [--frames 60] [--rounds 5] [--msaa 4|1] [--chromium /usr/bin/chromium] [--angle gl-egl|vulkan|swiftshader]
// Needs: apt-get install chromium; npm ci in tests/bench/peer (tools/bench_peer.sh does both).
import { spawnSync } from 'node:child_process';
import { createServer } from 'node:http';
import { mkdtempSync, readFileSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, extname, join, normalize } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));

function parse_args(argv) {
  const o = { ours: '', frames: 60, rounds: 5, msaa: 4, chromium: '/usr/bin/chromium', angle: 'gl-egl' };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i], next = () => argv[++i];
    if (a === '--ours') o.ours = next();
    else if (a === '--frames') o.frames = Math.max(3, parseInt(next(), 10));
    else if (a === '--rounds') o.rounds = Math.max(1, parseInt(next(), 10));
    else if (a === '--msaa') o.msaa = parseInt(next(), 10) === 1 ? 1 : 4;
    else if (a === '--chromium') o.chromium = next();
    else if (a === '--angle') o.angle = next();
    else throw new Error(`run_peer: unknown argument ${a} (see the usage at the top of run_peer.mjs)`);
  }
  if (!o.ours) throw new Error('run_peer: --ours PATH (bench_peer_ours) is required');
  return o;
}

function run_ours(path, args) {
  const r = spawnSync(path, args, { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`${path} ${args.join(' ')}: exit ${r.status}: ${r.stderr || r.error}`);
  return r.stdout;
}

// Static files for the page, on 127.0.0.1 only: the page, three.js, and the exported model and camera.
function serve(inputs) {
  const types = { '.html': 'text/html', '.mjs': 'text/javascript', '.js': 'text/javascript', '.json': 'application/json', '.glb': 'model/gltf-binary' };
  const roots = { '/three/': join(here, 'node_modules/three/'), '/': here };
  const exported = { '/model.glb': join(inputs, 'model.glb'), '/camera.json': join(inputs, 'camera.json') };
  const server = createServer((req, res) => {
    const url = decodeURIComponent(new URL(req.url, 'http://127.0.0.1').pathname);
    let file = exported[url];
    if (!file) {
      const prefix = url.startsWith('/three/') ? '/three/' : '/';
      file = normalize(join(roots[prefix], url.slice(prefix.length)));
      if (!file.startsWith(roots[prefix])) file = '';
    }
    try {
      if (!file || !statSync(file).isFile()) throw new Error('not found');
      res.writeHead(200, { 'Content-Type': types[extname(file)] || 'application/octet-stream' });
      res.end(readFileSync(file));
    } catch {
      res.writeHead(404).end();
    }
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
const fmt = (x) => x.toFixed(2);

async function main() {
  const o = parse_args(process.argv.slice(2));
  const inputs = mkdtempSync(join(tmpdir(), 'densehead-peer-'));
  run_ours(o.ours, ['--export', inputs]);
  const server = await serve(inputs);
  const browser = await chromium.launch({
    executablePath: o.chromium,
    args: ['--use-gl=angle', `--use-angle=${o.angle}`, '--ignore-gpu-blocklist', '--enable-unsafe-swiftshader',
           '--disable-gpu-vsync', '--disable-frame-rate-limit'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(`http://127.0.0.1:${server.address().port}/page.html?msaa=${o.msaa}`);
    await page.waitForFunction(() => window.peer_ready === true || false, null, { timeout: 120000 }).catch(() => {
      throw new Error(`three.js page did not get ready: ${errors.join('; ') || 'timeout'}`);
    });
    const theirs_info = await page.evaluate(() => window.coverage());
    const rows = [];
    let ours_info = null;
    for (let round = 0; round < o.rounds; ++round) {
      const ours = JSON.parse(run_ours(o.ours, ['--round', String(o.frames), '--msaa', String(o.msaa)]));
      ours_info = ours;
      const theirs = await page.evaluate((n) => window.run_frames(n, false), o.frames);
      const theirs_rb = await page.evaluate((n) => window.run_frames(n, true), o.frames);
      rows.push({ ours: ours.ms, ours_rb: ours.ms_readback, ours_flat: ours.ms_flat, theirs, theirs_rb });
      console.log(`round ${round + 1}: ours ${fmt(ours.ms)} ms (readback ${fmt(ours.ms_readback)}, flat shader ${fmt(ours.ms_flat)}), three.js ${fmt(theirs)} ms (readback ${fmt(theirs_rb)})`);
    }
    const col = (k) => rows.map((r) => r[k]);
    const ratios = (a, b) => rows.map((r) => r[b] / r[a]);  // our frames/s over theirs = their ms / ours
    const spread = (v) => `${fmt(Math.min(...v))}–${fmt(Math.max(...v))}`;
    console.log(`\nours: ${ours_info.device}; three.js r${(await import('three')).REVISION}: ${theirs_info.renderer}, ${Math.max(1, theirs_info.samples)}x MSAA, ${theirs_info.material}, ${theirs_info.vertices} vertices, ${theirs_info.morph_targets} morph targets`);
    console.log(`face pixel coverage: ours ${(100 * ours_info.coverage).toFixed(1)} %, three.js ${(100 * theirs_info.coverage).toFixed(1)} %`);
    console.log(`\n| 1280x720, ${o.msaa}x MSAA, ${o.frames} frames x ${o.rounds} rounds, interleaved | ours ms/frame | three.js ms/frame | our frames/s / theirs (median, spread over rounds) |`);
    console.log('|---|---:|---:|---:|');
    console.log(`| without readback (ours: 2 frames in flight; three.js: 1 pixel read per frame) | ${fmt(median(col('ours')))} | ${fmt(median(col('theirs')))} | ${fmt(median(ratios('ours', 'theirs')))}x (${spread(ratios('ours', 'theirs'))}) |`);
    console.log(`| ours with a flat fragment shader (no shading: the rasteriser's bound), no readback | ${fmt(median(col('ours_flat')))} | ${fmt(median(col('theirs')))} | ${fmt(median(ratios('ours_flat', 'theirs')))}x (${spread(ratios('ours_flat', 'theirs'))}) |`);
    console.log(`| with readback every frame (ours: RGBA32F; three.js: readPixels RGBA8) | ${fmt(median(col('ours_rb')))} | ${fmt(median(col('theirs_rb')))} | ${fmt(median(ratios('ours_rb', 'theirs_rb')))}x (${spread(ratios('ours_rb', 'theirs_rb'))}) |`);
  } finally {
    await browser.close();
    server.close();
    rmSync(inputs, { recursive: true, force: true });
  }
}

main().catch((e) => {
  console.error(e.message || e);
  process.exit(1);
});
