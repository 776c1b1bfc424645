// The folder helpers of the open / save-as dialog (server paths, either separator).
import { describe, expect, it } from 'vitest';
import { joinFolder, parentFolder } from '../src/panels/FileDialog';

describe('file dialog paths', () => {
  it('goes up one folder, and not above the top', () => {
    expect(parentFolder('/srv/machines/counter')).toBe('/srv/machines');
    expect(parentFolder('/srv/machines/counter/')).toBe('/srv/machines');
    expect(parentFolder('/srv')).toBe('/');
    expect(parentFolder('/')).toBeNull();
    expect(parentFolder('C:\\m\\counter')).toBe('C:\\m');
  });

  it('joins a folder and a name with the folder’s separator', () => {
    expect(joinFolder('/srv/machines', 'copy')).toBe('/srv/machines/copy');
    expect(joinFolder('/', 'copy')).toBe('/copy');
    expect(joinFolder('C:\\m', 'copy')).toBe('C:\\m\\copy');
  });
});
