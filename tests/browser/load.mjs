// A bounded load test of `advisor serve` on localhost: N simulate requests (default 1000) from C
// concurrent clients (default 8), each a keep-alive connection; every answer must be a 200
// with the simulate JSON. Prints the throughput and the latency percentiles.
//   node tests/browser/load.mjs [N] [C]
import http from "node:http";
import { startServer } from "./serve.mjs";

const total = Number(process.argv[2] || 1000), clients = Number(process.argv[3] || 8);
const server = await startServer();
const { hostname, port } = new URL(server.url);
const body = JSON.stringify({ mass: "47kg", opening: "0.42mm", response_time: "20ms" });
const agent = new http.Agent({ keepAlive: true, maxSockets: clients });

function one() {
  return new Promise((resolve, reject) => {
    const t0 = process.hrtime.bigint();
    const req = http.request({ hostname, port, path: "/api/simulate", method: "POST", agent,
      headers: { "content-type": "application/json", "content-length": Buffer.byteLength(body) } }, (res) => {
      let data = "";
      res.on("data", (c) => data += c);
      res.on("end", () => {
        const ms = Number(process.hrtime.bigint() - t0) / 1e6;
        if (res.statusCode !== 200 || !JSON.parse(data).metrics) reject(new Error(`HTTP ${res.statusCode}: ${data}`));
        else resolve(ms);
      });
    });
    req.on("error", reject);
    req.end(body);
  });
}

let next = 0, errors = 0;
const latencies = [];
const t0 = process.hrtime.bigint();
await Promise.all(Array.from({ length: clients }, async () => {
  while (next < total) {
    next += 1;
    try { latencies.push(await one()); } catch (e) { errors += 1; console.error(String(e)); }
  }
}));
const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
agent.destroy();
await server.stop();
latencies.sort((a, b) => a - b);
const p = (q) => latencies[Math.min(latencies.length - 1, Math.floor(q * latencies.length))].toFixed(2);
console.log(`load: ${total} simulate requests, ${clients} concurrent clients, ${seconds.toFixed(2)} s: ${(latencies.length / seconds).toFixed(0)} requests/s; latency p50 ${p(0.5)} ms, p95 ${p(0.95)} ms, p99 ${p(0.99)} ms, max ${latencies[latencies.length - 1].toFixed(2)} ms; ${errors} errors`);
console.log(`load: ${latencies.length} passed, ${errors} failed`);
process.exit(errors ? 1 : 0);
