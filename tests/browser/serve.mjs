// Start `advisor serve --port 0` (the binary $ADVISOR, default the release build) and give its
// address; stopped with the returned function.
import { spawn } from "node:child_process";
import { once } from "node:events";
import { createInterface } from "node:readline";
import { fileURLToPath } from "node:url";
import path from "node:path";

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../..");
export const advisor = process.env.ADVISOR || path.join(root, "target/release/advisor");

export async function startServer(extra = []) {
  const child = spawn(advisor, ["serve", "--port", "0", ...extra], { stdio: ["ignore", "pipe", "inherit"] });
  const lines = createInterface({ input: child.stdout });
  const [line] = await Promise.race([
    once(lines, "line"),
    once(child, "exit").then(([code]) => { throw new Error(`advisor serve exited with ${code}`); }),
  ]);
  const url = line.match(/http:\/\/[^ ]+\//)[0].replace(/\/$/, "");
  const stop = async () => {
    child.kill("SIGINT");
    const [code] = await once(child, "exit");
    if (code !== 0) throw new Error(`advisor serve stopped with ${code}`);
  };
  return { url, stop };
}
