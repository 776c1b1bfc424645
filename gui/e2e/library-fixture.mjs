// The library folder of the end-to-end tests (testdata/gui/libraries): robot/navigation/patrol (a hierarchy of two
// states fed by a scoped variable) and generic/wait (an execution state with a float input), in RAFCON's folder format.
import { cpSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { FIXTURES } from './harness.mjs';

/** A copy of the library folder in a fresh temp dir; returns the folder (give it to `rafcon serve --library-path`). */
export function libraryFolder() {
  const dir = join(mkdtempSync(join(tmpdir(), 'rafcon-e2e-libs-')), 'libs');
  cpSync(join(FIXTURES, 'libraries'), dir, { recursive: true });
  return dir;
}
