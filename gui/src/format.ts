// Display helpers for values in RAFCON's JSON conventions (tuples, opaque Python objects) and back.
import type { Json } from './model/types';

export function showValue(v: Json | undefined): string {
  if (v === undefined) return '';
  if (v && typeof v === 'object' && !Array.isArray(v)) {
    if (v.__jsonqualname__ === '__builtin__.tuple' && Array.isArray(v.items)) return `(${v.items.map(showValue).join(', ')}${v.items.length === 1 ? ',' : ''})`;
    if (typeof v.__jsonqualname__ === 'string' && typeof v.repr === 'string') return v.repr;
    if (typeof v.__type__ === 'string') return v.__type__.replace('__builtin__.', '');
  }
  if (v === null) return 'None';
  if (v === true) return 'True';
  if (v === false) return 'False';
  if (typeof v === 'string') return JSON.stringify(v);
  return JSON.stringify(v);
}

/** Text for an editable field: strings as they are, everything else as shown. */
export function editText(v: Json | undefined): string {
  return typeof v === 'string' ? v : showValue(v);
}

/** Parses what a user typed: JSON when it parses, otherwise the text as a string. */
export function parseValue(text: string): Json {
  const t = text.trim();
  if (t === '') return '';
  if (t === 'None') return null;
  if (t === 'True') return true;
  if (t === 'False') return false;
  try {
    return JSON.parse(t) as Json;
  } catch {
    return text;
  }
}
