// Opening files on the page (the file picker, a drop, the test hook): one scenario JSON through
// the library's load_scenario, or the files of one map through its importer. A bad file shows the
// library's message and keeps the current map.

const $ = (id) => document.getElementById(id);

/**
 * The page's file opener. `page`: {eng, show(msg, isError), syncControls(), pushUndo(),
 * dropUndo() (forget the last undo snapshot), save() (the map into the address),
 * updateTexts()}. Returns {openFiles(list), importText(text, from)}.
 */
export function fileOpener(page) {
  const { eng, show, syncControls, pushUndo, dropUndo, save, updateTexts } = page;

  /** The import options the user chose: the library's names. */
  function importOptions(files) {
    const opts = { pool: $('import-pool').value, radius: eng.radius };
    // Only ROS maps have unknown space (the library notes the option as ignored for others).
    if (files.some((f) => /\.ya?ml$/i.test(f.name))) opts.unknown = $('import-unknown').value;
    if ($('import-size').value) opts.size = Number($('import-size').value); // none: the file's own size when it fits
    return opts;
  }

  const isScenarioFile = (f) => /\.json$/i.test(f.name) || (() => {
    for (const b of f.bytes.subarray(0, 64)) {
      if (b === 0x7b) return true; // '{'
      if (![0x20, 0x09, 0x0a, 0x0d, 0xef, 0xbb, 0xbf].includes(b)) return false;
    }
    return false;
  })();

  /**
   * Open dropped or picked files: one scenario JSON (load_scenario), or the files of one map
   * (Moving AI .map; ROS .yaml with its .pgm/.png; a PNG/JPEG/PGM picture) through the library's
   * importer. A bad file shows the library's message and keeps the current map.
   */
  async function openFiles(list) {
    const names = list.map((f) => f.name).join(', ');
    let files;
    try {
      files = await Promise.all(list.map(async (f) => ({ name: f.name, bytes: new Uint8Array(await f.arrayBuffer()) })));
    } catch (e) {
      show(`Could not read ${names}: ${e.message}. Your current map is unchanged.`, true);
      return false;
    }
    const scenarios = files.filter(isScenarioFile);
    if (scenarios.length && files.length > 1) {
      show(`Could not open ${names}: open one scenario JSON at a time, or the files of one map. Your current map is unchanged.`, true);
      return false;
    }
    if (scenarios.length) return importText(scenarios[0].bytes, scenarios[0].name);
    pushUndo();
    const label = files.map((f) => f.name).join(' + ');
    try {
      $('status').textContent = `Importing ${label}…`;
      eng.autoRestart = false;
      eng.autoplayNext = true;
      const report = eng.importMap(files, importOptions(files));
      $('preset').value = '';
      syncControls();
      save();
      show(null); // the import report is in the status line (words.js statusText)
      updateTexts();
      return report;
    } catch (e) {
      dropUndo();
      show(`Could not import ${label}: ${e.message}. Your current map is unchanged.`, true);
      updateTexts();
      return false;
    }
  }

  function importText(text, from = 'file') {
    try {
      const warnings = eng.loadScenario(text);
      syncControls();
      $('preset').value = '';
      eng.autoRestart = false;
      eng.autoplayNext = true;
      save();
      show(warnings.length ? `Imported ${from}. Note: ${warnings.join('; ')}.` : `Imported ${from}.`);
      return true;
    } catch (e) {
      // The current map stays as it is.
      show(`Could not import ${from}: ${e.message}. Your current map is unchanged.`, true);
      return false;
    }
  }

  return { openFiles, importText };
}
