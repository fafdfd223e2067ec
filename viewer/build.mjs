// Builds dist/index.html: src/index.html with the bundled, minified viewer
// (three.js included) inlined, so the page needs no network and opens from
// file://. The CLI embeds dist/index.html (include_str!) and fills the
// `muslin-data` block with a run's data.
import { build } from "esbuild";
import { readFile, writeFile, mkdir } from "node:fs/promises";

const result = await build({
  entryPoints: ["src/main.ts"],
  bundle: true,
  minify: true,
  format: "iife",
  target: "es2020",
  write: false,
  legalComments: "none",
});
let script = result.outputFiles[0].text;
// The script is inlined: a literal "</script" inside it would end the tag.
script = script.replace(/<\/script/gi, "<\\/script");
const template = await readFile("src/index.html", "utf8");
const marker = "<!--MUSLIN_SCRIPT-->";
if (!template.includes(marker)) throw new Error(`src/index.html lacks ${marker}`);
const page = template.replace(marker, () => `<script>${script}</script>`);
await mkdir("dist", { recursive: true });
await writeFile("dist/index.html", page);
console.log(`dist/index.html: ${(page.length / 1024).toFixed(0)} KiB`);
