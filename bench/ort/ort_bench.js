// ONNX Runtime (CPU) peer: one tick at a time with the LSTM state carried.
//
// usage: node ort_bench.js MODEL.onnx NAME.npy ... [--threads N] [--ticks N]
//          [--warmup N] [--reset-every N] [--optimized OUT.onnx]
//          [--dump OUT.json] [--ranges OUT.json]
// Each NAME.npy holds [T, ...] ticks of model input NAME (tick t feeds row t % T).
// A model input X with no file is LSTM state: zeros at every reset tick, else
// the previous tick's output X_out. --dump writes every other output per tick
// over one pass of the T ticks, --ranges each output's [min, max] over that
// pass (calibration); then --ticks ticks are timed. Prints one JSON line.
'use strict';
const fs = require('fs');
const path = require('path');
const ort = require('onnxruntime-node');
const {readNpy} = require('./npy');

function parseArgs(argv) {
  const opts = {threads: 1, ticks: 100, warmup: 10, resetEvery: 10, files: []};
  const numeric = {'--threads': 'threads', '--ticks': 'ticks', '--warmup': 'warmup',
    '--reset-every': 'resetEvery'};
  const text = {'--optimized': 'optimized', '--dump': 'dump', '--ranges': 'ranges'};
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a in numeric) opts[numeric[a]] = Number(argv[++i]);
    else if (a in text) opts[text[a]] = argv[++i];
    else if (a.startsWith('--')) throw new Error(`unknown option ${a}`);
    else if (opts.model === undefined) opts.model = a;
    else opts.files.push(a);
  }
  if (opts.model === undefined) throw new Error('usage: ort_bench.js MODEL.onnx NAME.npy ...');
  return opts;
}

// VmHWM / VmRSS of this process image in MB. process.resourceUsage().maxRSS
// (getrusage) also counts the parent's peak when spawned by a large process,
// because Linux carries ru_maxrss across fork and exec.
function procStatusMb(field) {
  const status = fs.readFileSync('/proc/self/status', 'utf8');
  return Number(new RegExp(`^${field}:\\s+(\\d+) kB`, 'm').exec(status)[1]) / 1024;
}

function stats(samples) {
  const s = [...samples].sort((a, b) => a - b);
  const n = s.length;
  const median = n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2;
  return {median, p99: s[Math.min(n - 1, Math.round(0.99 * (n - 1)))], max: s[n - 1]};
}

class Stepper {
  constructor(session, files, resetEvery) {
    this.session = session;
    this.resetEvery = resetEvery;
    this.data = {};
    for (const f of files) this.data[path.basename(f, '.npy')] = readNpy(f);
    this.recorded = Object.values(this.data)[0].shape[0];
    const meta = Object.fromEntries(session.inputMetadata.map((m) => [m.name, m]));
    this.stateNames = session.inputNames.filter((n) => !(n in this.data));
    for (const n of this.stateNames) {
      if (!session.outputNames.includes(n + '_out')) {
        throw new Error(`input ${n} has neither a .npy file nor an output ${n}_out`);
      }
    }
    this.zeros = Object.fromEntries(this.stateNames.map((n) => {
      const shape = meta[n].shape;
      const size = shape.reduce((a, b) => a * b, 1);
      return [n, new ort.Tensor('float32', new Float32Array(size), shape)];
    }));
    this.state = {...this.zeros};
  }

  feeds(t) {
    const feeds = {};
    for (const [name, a] of Object.entries(this.data)) {
      const row = a.data.length / a.shape[0];
      const r = t % this.recorded;
      const tick = a.data.subarray(r * row, (r + 1) * row);  // a view, no copy
      feeds[name] = new ort.Tensor(a.type, tick, a.shape.slice(1));
    }
    if (t % this.resetEvery === 0) this.state = {...this.zeros};
    return Object.assign(feeds, this.state);
  }

  async step(t) {
    const out = await this.session.run(this.feeds(t));
    for (const n of this.stateNames) this.state[n] = out[n + '_out'];
    return out;
  }
}

async function recordPass(stepper, opts) {
  const stateOut = new Set(stepper.stateNames.map((n) => n + '_out'));
  const dumped = {};
  const ranges = {};
  for (let t = 0; t < stepper.recorded; t++) {
    const out = await stepper.step(t);
    for (const [name, v] of Object.entries(out)) {
      if (opts.dump && !stateOut.has(name)) {
        (dumped[name] = dumped[name] || []).push(Array.from(v.data));
      }
      let [lo, hi] = ranges[name] || [Infinity, -Infinity];
      for (const x of v.data) { if (x < lo) lo = x; if (x > hi) hi = x; }
      ranges[name] = [lo, hi];
    }
  }
  if (opts.dump) fs.writeFileSync(opts.dump, JSON.stringify(dumped));
  if (opts.ranges) fs.writeFileSync(opts.ranges, JSON.stringify(ranges));
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const rssBefore = procStatusMb('VmRSS');
  const sessionOptions = {
    intraOpNumThreads: opts.threads, interOpNumThreads: 1, executionMode: 'sequential',
    graphOptimizationLevel: 'all',
  };
  if (opts.optimized) sessionOptions.optimizedModelFilePath = opts.optimized;
  const t0 = process.hrtime.bigint();
  const session = await ort.InferenceSession.create(opts.model, sessionOptions);
  const loadMs = Number(process.hrtime.bigint() - t0) / 1e6;
  const stepper = new Stepper(session, opts.files, opts.resetEvery);
  if (opts.dump || opts.ranges) await recordPass(stepper, opts);
  const samples = [];
  for (let t = 0; t < opts.warmup + opts.ticks; t++) {
    const start = process.hrtime.bigint();
    await stepper.step(t);
    if (t >= opts.warmup) samples.push(Number(process.hrtime.bigint() - start) / 1e6);
  }
  const result = {
    ort: ort.env.versions.node, model: opts.model, threads: opts.threads, ticks: opts.ticks,
    load_ms: loadMs, peak_rss_mb: procStatusMb('VmHWM'), rss_before_session_mb: rssBefore,
    max_rss_getrusage_mb: process.resourceUsage().maxRSS / 1024,
  };
  if (samples.length) result.tick_ms = stats(samples);
  if (opts.optimized) result.optimized = opts.optimized;
  console.log(JSON.stringify(result));
}

main().catch((e) => { console.error(`ort_bench: ${e.message}`); process.exit(1); });
