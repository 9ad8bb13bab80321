// What the browser tests (tests/test_*.mjs) share: their command line, the npm packages and Debian's
// chromium they need (a missing one is a skip, exit 77, naming the tool, which scripts/test.sh turns
// into a failure), the headless launch, and the ok/FAIL lines with the exit status.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

export const chromiumPath = '/usr/bin/chromium';

// The script's positional arguments, or a usage line and exit 2 when any is missing.
export function scriptArgs(script, names) {
  const values = process.argv.slice(2, 2 + names.length);
  if (values.length < names.length || values.some((v) => !v)) {
    console.error(`usage: ${script} ${names.join(' ')}`);
    process.exit(2);
  }
  return values;
}

// playwright-core and the module files (paths under node_modules) from the checkout's package-lock.json,
// and chromium; skips (77) naming what is missing. Returns playwright and the node_modules folder.
export function browserTools(sourceDir, moduleFiles, missingWhat) {
  const root = path.resolve(sourceDir);
  const modules = path.join(root, 'node_modules');
  const require = createRequire(path.join(root, 'package.json'));
  let playwright;
  try {
    playwright = require('playwright-core');
    for (const m of moduleFiles) if (!fs.existsSync(path.join(modules, m))) throw new Error(m);
  } catch {
    console.log(`SKIPPED (tool: npm packages): ${missingWhat} is missing (run scripts/setup.sh)`);
    process.exit(77);
  }
  if (!fs.existsSync(chromiumPath)) {
    console.log('SKIPPED (tool: chromium): ' + chromiumPath + ' is missing (apt-get install chromium)');
    process.exit(77);
  }
  return { playwright, modules };
}

// Headless chromium with nothing of its own on the network (no updates, sync or QUIC), so a test's
// "no request outside the page" check sees only the page's requests.
export function launchChromium(playwright, extraArgs = []) {
  return playwright.chromium.launch({
    executablePath: chromiumPath,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', ...extraArgs],
  });
}

// One "ok" or "FAIL" line per check; exit() ends the process with 1 when any failed.
export class Checks {
  failures = 0;
  check = (ok, what) => {
    console.log((ok ? 'ok   ' : 'FAIL ') + what);
    if (!ok) this.failures++;
  };
  // An exception that ended the test early.
  fail = (err) => {
    console.log('FAIL ' + (err && err.stack ? err.stack : err));
    this.failures++;
  };
  exit(summary) {
    if (summary) console.log(this.failures ? `${this.failures} check(s) failed` : summary);
    process.exit(this.failures ? 1 : 0);
  }
}
