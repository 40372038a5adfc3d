// Bundle the editor page (three.js + src/) into ../roomflow/editor/static with esbuild; no CDN at run time.
import { build } from "esbuild";
import { copyFileSync, mkdirSync } from "node:fs";

const out = new URL("../roomflow/editor/static/", import.meta.url).pathname;
mkdirSync(out, { recursive: true });
await build({ entryPoints: ["src/main.js"], bundle: true, minify: true, format: "esm", target: "es2020",
  outfile: `${out}editor.js`, legalComments: "none", logLevel: "warning" });
for (const name of ["index.html", "editor.css"]) copyFileSync(name, `${out}${name}`);
console.log(`editor page built into ${out}`);
