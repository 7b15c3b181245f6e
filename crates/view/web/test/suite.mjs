// The pages the browser test drives, written with the roughtraj binary from the repository's
// examples and vehicle presets:
//
// - the demo's crater page (`plan --view`'s code path; Rocky 7, no limit violated): every check,
//   with playback, orbit and zoom;
// - `roughtraj view PLAN.json` of examples/grid.toml (a bounded map);
// - examples/my-rover.toml (a rigid four-wheel rover) with its pitch limit tightened to 0.1 rad
//   on its crater, as the CLI's test of limits does: violations flagged along the path, wheels
//   lifted (a rigid chassis rests on three), both from `plan --view` and `view PLAN.json`;
// - the other presets (osr with its front bogie, curiosity, husky) on the paper's crater;
// - a flat lattice (Nav2 JSON, examples/lattice-rocky7-flat.toml) and a terrain-aware set
//   (examples/lattice-rocky7-hills.toml on 2 × 2 start cells with a 0.15 rad pitch limit, our
//   JSON): feasible and infeasible primitives.
import { execFileSync } from 'node:child_process';
import { readFileSync, writeFileSync, mkdirSync, rmSync, existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../../../..');
const example = (name) => join(ROOT, 'examples', name);

/** Runs the CLI; a plan that does not converge (exit 3) still writes its files. */
function cli(bin, args, okCodes = [0]) {
  const t0 = Date.now();
  try {
    execFileSync(bin, args, { stdio: ['ignore', 'ignore', 'pipe'] });
  } catch (e) {
    if (!okCodes.includes(e.status)) {
      throw new Error(`roughtraj ${args.join(' ')} exited ${e.status}: ${String(e.stderr).trim()}`);
    }
  }
  console.log(`suite: roughtraj ${args[0]} ${args[1]} (${((Date.now() - t0) / 1000).toFixed(1)} s)`);
}

/** `text` with `from` replaced by `to`; fails if `from` is not in it (the example changed). */
function edit(text, from, to, what) {
  if (!text.includes(from)) throw new Error(`suite: ${what} no longer contains \`${from}\``);
  return text.replaceAll(from, to);
}

export function buildSuite(bin, work) {
  if (existsSync(work)) rmSync(work, { recursive: true });
  mkdirSync(work, { recursive: true });
  const at = (name) => join(work, name);
  const jobs = [];

  cli(bin, ['demo', '--out-dir', at('demo')]);
  jobs.push({ kind: 'plan', page: at('demo/crater.html'), data: at('demo/trajectory-3d.csv'), mode: 'full' });

  cli(bin, ['plan', example('grid.toml'), '--out', at('grid.json')]);
  cli(bin, ['plan', example('grid.toml'), '--out', at('grid.csv')]);
  cli(bin, ['view', at('grid.json'), '--out', at('grid.html')]);
  jobs.push({ kind: 'plan', page: at('grid.html'), data: at('grid.csv'), mode: 'quick' });

  const rover = readFileSync(example('my-rover.toml'), 'utf8');
  writeFileSync(at('tight-rover.toml'), edit(rover, 'max_pitch_rad = 0.5', 'max_pitch_rad = 0.1', 'examples/my-rover.toml'));
  const roverCrater = readFileSync(example('my-rover-crater.toml'), 'utf8');
  writeFileSync(at('tight.toml'), edit(roverCrater, 'file = "my-rover.toml"', 'file = "tight-rover.toml"', 'examples/my-rover-crater.toml'));
  cli(bin, ['plan', at('tight.toml'), '--out', at('tight.csv'), '--view', at('tight.html')], [0, 3]);
  cli(bin, ['plan', at('tight.toml'), '--out', at('tight.json')], [0, 3]);
  cli(bin, ['view', at('tight.json'), '--out', at('tight-viewed.html')]);
  jobs.push({ kind: 'plan', page: at('tight.html'), data: at('tight.csv'), mode: 'quick' });
  jobs.push({ kind: 'plan', page: at('tight-viewed.html'), data: at('tight.csv'), mode: 'quick' });

  const crater = readFileSync(example('crater.toml'), 'utf8');
  for (const preset of ['osr', 'curiosity', 'husky']) {
    writeFileSync(at(`${preset}.toml`), edit(crater, 'preset = "rocky7"', `preset = "${preset}"`, 'examples/crater.toml'));
    cli(bin, ['plan', at(`${preset}.toml`), '--out', at(`${preset}.csv`), '--view', at(`${preset}.html`)], [0, 3]);
    jobs.push({ kind: 'plan', page: at(`${preset}.html`), data: at(`${preset}.csv`), mode: 'quick' });
  }

  cli(bin, ['lattice', example('lattice-rocky7-flat.toml'), '--out', at('flat-lattice.json')]);
  cli(bin, ['view', at('flat-lattice.json'), '--out', at('flat-lattice.html')]);
  jobs.push({ kind: 'lattice', page: at('flat-lattice.html'), data: at('flat-lattice.json') });

  let hills = readFileSync(example('lattice-rocky7-hills.toml'), 'utf8');
  hills = edit(hills, 'path = "hills.asc"', `path = ${JSON.stringify(example('hills.asc'))}`, 'examples/lattice-rocky7-hills.toml');
  hills = edit(hills, 'i_max = 19', 'i_max = 16', 'examples/lattice-rocky7-hills.toml');
  hills = edit(hills, 'j_max = 19', 'j_max = 16', 'examples/lattice-rocky7-hills.toml');
  // A pitch limit that some of these primitives exceed (at 0.35 rad all 160 are feasible).
  hills = edit(hills, 'max_pitch_rad = 0.35', 'max_pitch_rad = 0.15', 'examples/lattice-rocky7-hills.toml');
  writeFileSync(at('hills-lattice.toml'), hills);
  cli(bin, ['lattice', at('hills-lattice.toml'), '--format', 'json', '--out', at('hills-lattice.json')]);
  cli(bin, ['view', at('hills-lattice.json'), '--out', at('hills-lattice.html')]);
  jobs.push({ kind: 'lattice', page: at('hills-lattice.html'), data: at('hills-lattice.json') });
  return jobs;
}
