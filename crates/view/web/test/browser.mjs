// End-to-end test of roughtraj view pages in headless Chromium, driven as a person would: open
// the page, look (is anything drawn?), drag the time slider, press play, change the speed,
// orbit, zoom, reset the view; and check the page's readout, path colours and lifted wheels
// against the plan's CSV; for a lattice, choose start headings and count what is drawn against
// the lattice file.
//
//   node browser.mjs [--screenshots DIR] --roughtraj BIN --work DIR
//       writes every page of the suite with the roughtraj binary BIN into DIR (suite.mjs) and
//       tests them
//   node browser.mjs [--screenshots DIR] [--quick] PAGE.html TRAJECTORY.csv … [--lattice PAGE.html LATTICE.json …]
//       tests the given pages (--quick: skip playback, orbit and zoom for the pages after it)
//
// Chromium: $CHROMIUM or /usr/bin/chromium (Debian's package). Prints one line per check and
// closes with "browser: N passed, M failed"; exits 1 if any check failed.
import { chromium } from 'playwright-core';
import { readFileSync, mkdirSync, writeFileSync, existsSync } from 'node:fs';
import { resolve, basename, join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { buildSuite } from './suite.mjs';

const args = process.argv.slice(2);
let screenshotDir = null;
let roughtraj = null;
let work = null;
const jobs = []; // { kind: 'plan' | 'lattice', page, data, mode: 'full' | 'quick' }
let mode = 'full';
for (let k = 0; k < args.length; k++) {
  const a = args[k];
  if (a === '--screenshots') screenshotDir = resolve(args[++k]);
  else if (a === '--roughtraj') roughtraj = resolve(args[++k]);
  else if (a === '--work') work = resolve(args[++k]);
  else if (a === '--quick') mode = 'quick';
  else if (a === '--lattice') { jobs.push({ kind: 'lattice', page: args[k + 1], data: args[k + 2] }); k += 2; }
  else { jobs.push({ kind: 'plan', page: a, data: args[k + 1], mode }); k += 1; }
}
if (screenshotDir) mkdirSync(screenshotDir, { recursive: true });
if (roughtraj) {
  if (!work) { console.error('browser: --roughtraj needs --work DIR'); process.exit(2); }
  jobs.push(...buildSuite(roughtraj, work));
}
if (jobs.length === 0 || jobs.some((j) => !j.page || !j.data)) {
  console.error('usage: node browser.mjs [--screenshots DIR] (--roughtraj BIN --work DIR | [--quick] PAGE.html TRAJECTORY.csv … [--lattice PAGE.html LATTICE.json …])');
  process.exit(2);
}
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
if (!existsSync(executablePath)) {
  console.error(`browser: no Chromium at ${executablePath}; install Debian's chromium (apt-get install chromium) or set CHROMIUM`);
  process.exit(1);
}

let passed = 0;
let failed = 0;
// Each page's test logs through its own function (pages run concurrently; see the end).
function checker(log) {
  return (name, ok, detail = '') => {
    if (ok) passed += 1;
    else failed += 1;
    log(`${ok ? 'ok  ' : 'FAIL'} ${name}${detail ? ` (${detail})` : ''}`);
  };
}
const check = checker(console.log);

/** The CSV as { header: [...], rows: [[numbers]] }. */
function readCsv(path) {
  const lines = readFileSync(path, 'utf8').trim().split(/\r?\n/);
  const header = lines[0].split(',');
  // Rust writes ±∞ as inf / -inf and NaN as NaN.
  const num = (v) => (v === 'inf' ? Infinity : v === '-inf' ? -Infinity : v === '' ? NaN : Number(v));
  const rows = lines.slice(1).map((l) => l.split(',').map(num));
  return { header, rows, col: (name) => header.indexOf(name) };
}

// Readout keys and the digits the page shows them with: checked against the CSV (the state
// always; the joints and hazard columns the CSV has).
const READOUT_STATE = { t: 3, x: 4, y: 4, z: 4, roll: 4, pitch: 4, yaw: 4, v: 3, omega: 3 };
const READOUT_OPTIONAL = { rocker_left: 4, rocker_right: 4, bogie_left: 4, bogie_right: 4,
  stability_margin: 4, clearance: 4, joint_margin: 4, lifted_wheels: 0, hazard_flags: 0 };
const readoutKeys = (csv) => ({ ...READOUT_STATE,
  ...Object.fromEntries(Object.entries(READOUT_OPTIONAL).filter(([k]) => csv.col(k) >= 0)) });
const same = (a, b) => a === b || (Number.isNaN(a) && Number.isNaN(b));
const SYMBOL = (v) => (Number.isNaN(v) ? '—' : v > 0 ? '∞' : '−∞');

async function readout(page) {
  return page.$$eval('#readout td.value', (cells) => Object.fromEntries(
    cells.map((c) => [c.dataset.key, { text: c.textContent, value: Number(c.dataset.value) }])));
}

/** Moves the slider to sample i as a keyboard or script would (an input event). */
async function gotoSample(page, i) {
  await page.evaluate((i) => {
    const s = document.getElementById('time');
    s.value = String(i);
    s.dispatchEvent(new Event('input'));
  }, i);
}

/** Every readout value equals row `i` of the CSV (exactly), and its text rounds it. */
function readoutMatches(r, csv, i) {
  const problems = [];
  for (const [key, digits] of Object.entries(readoutKeys(csv))) {
    const c = csv.col(key);
    if (c < 0) { problems.push(`CSV has no ${key}`); continue; }
    const want = csv.rows[i][c];
    const got = r[key];
    if (!got) { problems.push(`no readout for ${key}`); continue; }
    if (!same(got.value, want)) problems.push(`${key} = ${got.value}, CSV ${want}`);
    if (Number.isFinite(want) ? Math.abs(Number(got.text) - want) > 0.5 * 10 ** -digits + 1e-12 : got.text !== SYMBOL(want)) {
      problems.push(`${key} shows ${got.text}, CSV ${want}`);
    }
  }
  return problems;
}

const BACKGROUND = [0xdf, 0xe6, 0xee];

/** Pixel statistics of PNG screenshots, decoded by the browser itself on a blank page. */
async function pixelStats(helper, pngA, pngB = null) {
  return helper.evaluate(async ([a, b, bg]) => {
    const decode = async (b64) => {
      const blob = await (await fetch(`data:image/png;base64,${b64}`)).blob();
      const bitmap = await createImageBitmap(blob);
      const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
      const ctx = canvas.getContext('2d');
      ctx.drawImage(bitmap, 0, 0);
      return ctx.getImageData(0, 0, bitmap.width, bitmap.height).data;
    };
    const pa = await decode(a);
    let nonBackground = 0;
    let red = 0; // pixels of the violation colour #e41a1c (lines are unlit)
    for (let k = 0; k < pa.length; k += 4) {
      if (Math.abs(pa[k] - bg[0]) > 6 || Math.abs(pa[k + 1] - bg[1]) > 6 || Math.abs(pa[k + 2] - bg[2]) > 6) nonBackground += 1;
      if (Math.abs(pa[k] - 0xe4) < 24 && Math.abs(pa[k + 1] - 0x1a) < 24 && Math.abs(pa[k + 2] - 0x1c) < 24) red += 1;
    }
    let differing = null;
    if (b) {
      const pb = await decode(b);
      differing = 0;
      for (let k = 0; k < pa.length; k += 4) {
        if (pa[k] !== pb[k] || pa[k + 1] !== pb[k + 1] || pa[k + 2] !== pb[k + 2]) differing += 1;
      }
    }
    return { pixels: pa.length / 4, nonBackground, differing, red };
  }, [pngA.toString('base64'), pngB ? pngB.toString('base64') : null, BACKGROUND]);
}

/** Largest | |centre − contact| − r | over the wheels at sample i (m). */
async function wheelContactGap(page, csv, i) {
  const { centres, radii } = await page.evaluate(() => ({
    centres: window.roughtrajView.wheelCentres(), radii: window.roughtrajView.wheelRadii }));
  let worst = 0;
  for (const [name, c] of Object.entries(centres)) {
    const radius = radii[name];
    const p = ['x', 'y', 'z'].map((a) => csv.rows[i][csv.col(`${name}_${a}`)]);
    const d = Math.hypot(c[0] - p[0], c[1] - p[1], c[2] - p[2]);
    worst = Math.max(worst, Number.isFinite(d) ? Math.abs(d - radius) : Infinity); // no CSV column: fails
  }
  return worst;
}

async function dragSliderTo(page, fraction) {
  const box = await page.locator('#time').boundingBox();
  const y = box.y + box.height / 2;
  const value = Number(await page.locator('#time').inputValue());
  const max = Number(await page.locator('#time').getAttribute('max'));
  // Grab the thumb where it is, then drag.
  const thumb = 8; // px: half the thumb, where Chromium's track starts and ends
  const at = (f) => box.x + thumb + f * (box.width - 2 * thumb);
  await page.mouse.move(at(value / max), y);
  await page.mouse.down();
  await page.mouse.move(at((value / max + fraction) / 2), y, { steps: 5 });
  await page.mouse.move(at(fraction), y, { steps: 5 });
  await page.mouse.up();
}

async function shot(page) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  return page.locator('#view canvas').screenshot();
}

async function testPage(browser, helper, pagePath, csvPath, mode = 'full', log = console.log) {
  const check = checker(log);
  const name = basename(pagePath);
  log(`# ${name} against ${basename(csvPath)}${mode === 'quick' ? ' (quick: no playback, orbit or zoom)' : ''}`);
  const csv = readCsv(csvPath);
  const url = pathToFileURL(resolve(pagePath)).href;
  const context = await browser.newContext({ viewport: { width: 1024, height: 640 } });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => {
    const u = r.url();
    if (u !== url && !u.startsWith('data:') && !u.startsWith('blob:')) requests.push(u);
  });
  await page.goto(url);
  const ready = await page.waitForSelector('body[data-ready="true"]', { timeout: 60000 })
    .then(() => true, () => false);
  check(`${name}: the page's script runs to the end`, ready, errors.join(' | '));
  if (!ready) { await context.close(); return; }

  const n = await page.evaluate(() => window.roughtrajView.sampleCount);
  check(`${name}: one slider step per CSV row`, n === csv.rows.length && Number(await page.locator('#time').getAttribute('max')) === n - 1,
    `${n} samples, ${csv.rows.length} rows`);

  const first = await shot(page);
  if (screenshotDir) writeFileSync(join(screenshotDir, name.replace(/\.html?$/, '.png')), await page.screenshot());
  const s0 = await pixelStats(helper, first);
  check(`${name}: the canvas is not blank`, s0.nonBackground > 0.2 * s0.pixels,
    `${(100 * s0.nonBackground / s0.pixels).toFixed(1)}% of pixels differ from the background`);

  let problems = readoutMatches(await readout(page), csv, 0);
  check(`${name}: the readout at the first sample is the CSV's first row`, problems.length === 0, problems.join('; '));
  let gap = await wheelContactGap(page, csv, 0);
  check(`${name}: every wheel touches its contact point at the first sample`, gap < 1e-3, `worst ${(gap * 1e3).toFixed(3)} mm off the rim`);

  // Drag the slider to 60%: the rover moves, the readout follows the sample.
  await dragSliderTo(page, 0.6);
  const i = Number(await page.locator('#time').inputValue());
  check(`${name}: dragging the slider moves to a later sample`, i > 0.45 * (n - 1) && i < 0.75 * (n - 1), `sample ${i} of ${n - 1}`);
  const moved = await shot(page);
  const sm = await pixelStats(helper, first, moved);
  check(`${name}: the picture changes when the slider moves`, sm.differing > 100, `${sm.differing} pixels differ`);
  problems = readoutMatches(await readout(page), csv, i);
  check(`${name}: the readout shows that sample's values`, problems.length === 0, problems.join('; '));
  gap = await wheelContactGap(page, csv, i);
  check(`${name}: every wheel touches its contact point there`, gap < 1e-3, `worst ${(gap * 1e3).toFixed(3)} mm off the rim`);

  // Drag to the far right: the last sample, the CSV's last row.
  await dragSliderTo(page, 1.05);
  const last = Number(await page.locator('#time').inputValue());
  problems = readoutMatches(await readout(page), csv, csv.rows.length - 1);
  check(`${name}: at the end of the slider the readout is the CSV's last row`, last === n - 1 && problems.length === 0,
    `sample ${last}; ${problems.join('; ')}`);
  gap = await wheelContactGap(page, csv, n - 1);
  check(`${name}: every wheel touches its contact point at the last sample`, gap < 1e-3, `worst ${(gap * 1e3).toFixed(3)} mm off the rim`);

  // Every wheel of the CSV (its contact columns <name>_x, _y, _z) is drawn, and no other.
  const csvWheels = csv.header.filter((h) => h.endsWith('_x') && csv.col(h.replace(/_x$/, '_z')) >= 0)
    .map((h) => h.replace(/_x$/, '')).sort();
  const drawnWheels = Object.keys(await page.evaluate(() => window.roughtrajView.wheelCentres())).sort();
  check(`${name}: the page draws every wheel of the CSV`, csvWheels.length > 0 && csvWheels.join() === drawnWheels.join(),
    `CSV ${csvWheels.join(' ')}; drawn ${drawnWheels.join(' ')}`);

  if (csv.col('hazard_flags') >= 0) await hazardChecks(page, helper, name, csv, check);

  if (mode === 'quick') {
    check(`${name}: no console errors`, errors.length === 0, errors.slice(0, 3).join(' | '));
    check(`${name}: no network request`, requests.length === 0, requests.slice(0, 3).join(' '));
    await context.close();
    return;
  }

  // Play: trajectory time runs at the chosen speed times the wall clock; pause stops it; at the
  // end playback stops. The rate is measured in the page from the click on play (the test's
  // round trips take seconds while software WebGL renders the animation); clicks are real
  // mouse clicks at the button (`force` skips Playwright's wait for two still frames).
  // The rate is the slope of the readout's t against the wall clock at the moments the readout
  // changes (a MutationObserver stamps each change), so slow frames do not bias it.
  const measureFromClick = (ms) => page.evaluate((ms) => {
    window.__rate = null;
    const cell = document.querySelector('#readout td.value[data-key="t"]');
    document.getElementById('play').addEventListener('click', () => {
      const stamps = [];
      const observer = new MutationObserver(() => stamps.push([performance.now(), Number(cell.dataset.value)]));
      observer.observe(cell, { attributes: true, attributeFilter: ['data-value'] });
      setTimeout(() => {
        observer.disconnect();
        const [a, b] = [stamps[0], stamps[stamps.length - 1]];
        window.__rate = stamps.length >= 2 && b[0] > a[0] ? (b[1] - a[1]) / ((b[0] - a[0]) / 1000) : -1;
      }, ms);
    }, { once: true });
  }, ms);
  const rate = async () => (await page.waitForFunction(() => window.__rate !== null && window.__rate, null, { timeout: 30000 })).jsonValue();
  await page.selectOption('#speed', '0.25');
  await measureFromClick(2000);
  await page.click('#play', { force: true }); // from the end, play restarts at the start
  const rQuarter = await rate();
  await page.click('#play', { force: true });
  const paused = await page.evaluate(() => window.roughtrajView.index());
  await page.waitForTimeout(500);
  const still = await page.evaluate(() => window.roughtrajView.index());
  check(`${name}: pause stops the rover`, paused === still && paused > 0 && paused < n - 1 && (await page.textContent('#play')).includes('play'),
    `index ${paused} → ${still}`);
  await page.selectOption('#speed', '4');
  await measureFromClick(600);
  await page.click('#play', { force: true }); // resumes where it paused
  const rFour = await rate();
  // ±20%: the readout shows whole samples (25 ms steps of trajectory time).
  check(`${name}: play at ¼× runs trajectory time at a quarter of the wall clock`, rQuarter > 0.18 && rQuarter < 0.32,
    `${rQuarter.toFixed(3)} s per s`);
  check(`${name}: at 4× it runs at four times the wall clock`, rFour > 3.2 && rFour < 4.8,
    `${rFour.toFixed(2)} s per s`);
  const stopped = await page.waitForFunction((last) => window.roughtrajView.index() === last
    && document.getElementById('play').textContent.includes('play'), n - 1, { timeout: 30000 }).then(() => true, () => false);
  check(`${name}: playback stops at the last sample`, stopped);

  // Orbit (left drag), zoom (wheel), then reset the view: back to the same picture.
  await page.locator('#time').focus();
  await page.keyboard.press('Home');
  await page.locator('#time').blur(); // no focus ring in the pictures compared
  const view = await page.locator('#view canvas').boundingBox();
  const cx = view.x + view.width / 2, cy = view.y + view.height / 2;
  await page.mouse.move(cx, cy);
  const home = await shot(page);
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx + 180, cy + 40, { steps: 8 });
  await page.mouse.up();
  const orbited = await shot(page);
  await page.mouse.move(cx, cy); // over the view, not a panel
  await page.mouse.wheel(0, -600);
  await page.waitForTimeout(200);
  const zoomed = await shot(page);
  await page.click('#reset');
  await page.mouse.move(cx, cy); // off the button: no hover highlight in the picture
  const reset = await shot(page);
  const so = await pixelStats(helper, home, orbited);
  const sz = await pixelStats(helper, orbited, zoomed);
  const sr = await pixelStats(helper, home, reset);
  check(`${name}: dragging on the view orbits the camera`, so.differing > 0.1 * so.pixels, `${so.differing} pixels differ`);
  check(`${name}: the mouse wheel zooms`, sz.differing > 0.1 * sz.pixels, `${sz.differing} pixels differ`);
  check(`${name}: reset view restores the first view`, sr.differing < 0.002 * sr.pixels, `${sr.differing} pixels differ`);
  if (screenshotDir && sr.differing >= 0.002 * sr.pixels) {
    writeFileSync(join(screenshotDir, `${name}-home.png`), home);
    writeFileSync(join(screenshotDir, `${name}-reset.png`), reset);
  }

  check(`${name}: no console errors`, errors.length === 0, errors.slice(0, 3).join(' | '));
  check(`${name}: no network request`, requests.length === 0, requests.slice(0, 3).join(' '));
  await context.close();
}


/**
 * The hazards drawn as the CSV has them: the 3D path is the violation colour exactly at the
 * samples whose hazard_flags are set (the drawn line's colours), red pixels appear on screen
 * when there are violations and not otherwise, the legend names the violated limits, the
 * readout shows each sample's hazard values, and the wheels drawn lifted are the CSV's lifted
 * wheels (the `lifted_wheels` count of largest gaps).
 */
async function hazardChecks(page, helper, name, csv, check) {
  const flags = csv.rows.map((r) => r[csv.col('hazard_flags')]);
  const violating = flags.map((f, i) => (f !== 0 ? i : -1)).filter((i) => i >= 0);
  const { colours, red } = await page.evaluate(() => ({
    colours: window.roughtrajView.pathColours && window.roughtrajView.pathColours(),
    red: window.roughtrajView.violationColour }));
  const wrong = colours ? flags.map((f, i) => ((colours[i] === red) !== (f !== 0) ? i : -1)).filter((i) => i >= 0) : null;
  check(`${name}: the 3D path is red exactly where the CSV flags a violation`, colours !== null && colours.length === flags.length && wrong.length === 0,
    colours ? `${violating.length} flagged samples${violating.length ? ` (${violating[0]}–${violating[violating.length - 1]})` : ''}; wrong colour at ${wrong.slice(0, 5).join(' ')}` : 'no path colours');
  // The canvas alone: the panels (the legend's red swatch) hidden.
  await gotoSample(page, 0);
  const hide = await page.addStyleTag({ content: 'header, aside, footer { visibility: hidden !important; }' });
  const s = await pixelStats(helper, await shot(page));
  await hide.evaluate((e) => e.remove());
  check(`${name}: ${violating.length ? 'violations show red on screen' : 'no red on screen without a violation'}`,
    violating.length ? s.red > 20 : s.red === 0, `${s.red} red pixels`);
  const legend = await page.textContent('#legend');
  const bits = [[1, 'roll'], [2, 'pitch'], [4, 'stability margin'], [8, 'clearance'], [16, 'joint margin']];
  const named = bits.filter(([b]) => flags.some((f) => f & b)).map(([, n]) => n);
  check(`${name}: the legend names the violated limits`, named.every((n) => legend.includes(n)) && (named.length > 0) === legend.includes('violates a limit'),
    `CSV: ${named.join(', ') || 'none'}; legend: ${legend.slice(0, 160)}`);
  // Samples to check: first, the first flagged, the first and the most with a lifted wheel, the
  // middle, the last.
  const lifted = csv.rows.map((r) => r[csv.col('lifted_wheels')]);
  const firstLifted = lifted.findIndex((l) => l > 0);
  const mostLifted = lifted.indexOf(Math.max(...lifted.filter(Number.isFinite)));
  const samples = [...new Set([0, violating[0], firstLifted, mostLifted, csv.rows.length >> 1, csv.rows.length - 1]
    .filter((i) => i !== undefined && i >= 0))];
  const gapColumns = csv.header.filter((h) => h.endsWith('_gap'));
  const readoutProblems = [];
  const liftProblems = [];
  for (const i of samples) {
    await gotoSample(page, i);
    readoutProblems.push(...readoutMatches(await readout(page), csv, i).map((p) => `sample ${i}: ${p}`));
    const byGap = gapColumns.map((c) => [c.replace(/_gap$/, ''), csv.rows[i][csv.col(c)]]).sort((a, b) => b[1] - a[1]);
    const want = byGap.slice(0, lifted[i]).map(([w]) => w).sort();
    const got = await page.evaluate(() => window.roughtrajView.liftedWheels());
    if (want.join() !== got.join()) liftProblems.push(`sample ${i}: CSV ${want.join(' ') || 'none'}, drawn ${got.join(' ') || 'none'}`);
  }
  check(`${name}: the readout shows the hazard values of samples ${samples.join(', ')}`, readoutProblems.length === 0, readoutProblems.slice(0, 4).join('; '));
  check(`${name}: the wheels drawn lifted are the CSV's lifted wheels (samples ${samples.join(', ')}; ${lifted.filter((l) => l > 0).length} samples have one)`,
    liftProblems.length === 0, liftProblems.slice(0, 4).join('; '));
}

/** A lattice page against its file: selecting a start heading draws exactly its primitives. */
async function testLattice(browser, helper, pagePath, jsonPath, log = console.log) {
  const check = checker(log);
  const name = basename(pagePath);
  log(`# ${name} against ${basename(jsonPath)}`);
  const file = JSON.parse(readFileSync(jsonPath, 'utf8'));
  // Ours (format roughtraj-lattice: a terrain set's rows, or the flat lattice) or Nav2's.
  const rows = file.terrain ?? null;
  const items = rows
    ? rows.map((r) => ({ heading: r.start_angle_index, feasible: r.feasible, points: r.path.length }))
    : (file.lattice ?? file).primitives.map((p) => ({ heading: p.start_angle_index, feasible: undefined, points: p.poses.length + 1 }));
  const headings = (file.lattice_metadata ?? file.lattice).heading_angles.length;
  const url = pathToFileURL(resolve(pagePath)).href;
  const context = await browser.newContext({ viewport: { width: 1024, height: 640 } });
  const page = await context.newPage();
  const errors = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => {
    const u = r.url();
    if (u !== url && !u.startsWith('data:') && !u.startsWith('blob:')) requests.push(u);
  });
  await page.goto(url);
  const ready = await page.waitForSelector('body[data-ready="true"]', { timeout: 60000 }).then(() => true, () => false);
  check(`${name}: the page's script runs to the end`, ready, errors.join(' | '));
  if (!ready) { await context.close(); return; }
  const drawable = items.filter((p) => p.points >= 2);
  const all = await page.evaluate(() => window.roughtrajView.drawn());
  const options = await page.$$eval('#heading option', (os) => os.map((o) => o.value));
  check(`${name}: all headings: every primitive of the file is drawn`, all.total === drawable.length,
    `${all.total} drawn, file ${items.length} (${items.length - drawable.length} without a path)`);
  check(`${name}: the heading control offers each of the ${headings} start headings`, options.length === headings + 1 && options[0] === 'all');
  const first = await shot(page);
  if (screenshotDir) writeFileSync(join(screenshotDir, name.replace(/\.html?$/, '.png')), await page.screenshot());
  const s0 = await pixelStats(helper, first);
  check(`${name}: the canvas is not blank`, s0.nonBackground > 0.2 * s0.pixels,
    `${(100 * s0.nonBackground / s0.pixels).toFixed(1)}% of pixels differ from the background`);
  const problems = [];
  let selectedShot = null;
  for (let k = 0; k < headings; k++) {
    await page.selectOption('#heading', String(k));
    const d = await page.evaluate(() => window.roughtrajView.drawn());
    const want = drawable.filter((p) => p.heading === k);
    const wantFeasible = want.filter((p) => p.feasible === true).length;
    const wantInfeasible = want.filter((p) => p.feasible === false).length;
    if (d.total !== want.length) problems.push(`heading ${k}: ${d.total} drawn, file ${want.length}`);
    if (d.total > 0 && d.headings.join() !== String(k)) problems.push(`heading ${k}: drawn headings ${d.headings.join(' ')}`);
    if (rows && (d.feasibleColour !== wantFeasible || d.infeasibleColour !== wantInfeasible)) {
      problems.push(`heading ${k}: ${d.feasibleColour} blue / ${d.infeasibleColour} red drawn, file ${wantFeasible} feasible / ${wantInfeasible} not`);
    }
    if (k === 0) selectedShot = await shot(page);
  }
  check(`${name}: selecting each start heading draws exactly its primitives${rows ? ' (feasible blue, infeasible red)' : ''}`,
    problems.length === 0, problems.slice(0, 4).join('; '));
  const sd = await pixelStats(helper, first, selectedShot);
  check(`${name}: the picture changes when a heading is selected`, sd.differing > 100, `${sd.differing} pixels differ`);
  if (rows) {
    const feasible = items.filter((p) => p.feasible).length;
    check(`${name}: the file has feasible and infeasible primitives to tell apart`, feasible > 0 && feasible < items.length,
      `${feasible} of ${items.length} feasible`);
  }
  await page.selectOption('#heading', 'all');
  const back = await page.evaluate(() => window.roughtrajView.drawn());
  check(`${name}: all headings again draws them all`, back.total === drawable.length);
  check(`${name}: no console errors`, errors.length === 0, errors.slice(0, 3).join(' | '));
  check(`${name}: no network request`, requests.length === 0, requests.slice(0, 3).join(' '));
  await context.close();
}

const started = Date.now();
const browser = await chromium.launch({
  executablePath,
  headless: true,
  // As /work/.library/env/machines/rust.md prescribes for this machine's closed network; a fresh
  // profile directory is Playwright's default. SwiftShader gives WebGL without a GPU.
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
});
try {
  const helperContext = await browser.newContext();
  const helper = await helperContext.newPage();
  // Pages with playback checks run alone (they time the animation against the wall clock); the
  // others two at a time, each in its own context, their output printed page by page.
  const runJob = async (job) => {
    const t0 = Date.now();
    const lines = [];
    const log = (line) => lines.push(line);
    if (job.kind === 'lattice') await testLattice(browser, helper, job.page, job.data, log);
    else await testPage(browser, helper, job.page, job.data, job.mode, log);
    log(`  (${((Date.now() - t0) / 1000).toFixed(1)} s)`);
    console.log(lines.join('\n'));
  };
  for (const job of jobs.filter((j) => j.kind === 'plan' && j.mode === 'full')) await runJob(job);
  const rest = jobs.filter((j) => !(j.kind === 'plan' && j.mode === 'full'));
  const lanes = Array.from({ length: 2 }, async () => {
    while (rest.length > 0) await runJob(rest.shift());
  });
  await Promise.all(lanes);
} catch (e) {
  check('the browser test ran to the end', false, String(e && e.stack || e));
} finally {
  await browser.close();
}
console.log(`browser test: ${((Date.now() - started) / 1000).toFixed(1)} s`);
console.log(`browser: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 && passed > 0 ? 0 : 1);
