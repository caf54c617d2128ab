// A second language against the real server: Node with @grpc/grpc-js, the service loaded from the
// descriptor set the build generates (protoc --descriptor_set_out, tests/CMakeLists.txt), no
// hand-written types. Uploads a tetrahedron as raw little-endian arrays (MESH_FORMAT_RAW), reads
// its geometry back through the chunked GetMeshGeometry stream and checks it bit for bit. Starts
// fuzzygeo-server on port 0 and checks its exit status after SIGTERM.
'use strict';
const assert = require('node:assert/strict');
const {spawn} = require('node:child_process');
const fs = require('node:fs');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');

const descriptors = fs.readFileSync(process.env.FUZZYGEO_DESCRIPTORS);
const definition = protoLoader.loadFileDescriptorSetFromBuffer(descriptors, {enums: String, longs: Number,
                                                                     defaults: true});
const v1 = grpc.loadPackageDefinition(definition).fuzzygeo.v1;

const positions = new Float64Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]);
const faces = new Int32Array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]);

function startServer() {
  const server = spawn(process.env.FUZZYGEO_SERVER_BINARY,
                       ['--store', 'memory', '--listen', '127.0.0.1:0'],
                       {stdio: ['ignore', 'pipe', 'pipe']});
  let log = '';
  server.stderr.on('data', (d) => { log += d; });
  const address = new Promise((resolve, reject) => {
    let out = '';
    server.stdout.on('data', (d) => {
      out += d;
      const m = /listening on (\S+)/.exec(out);
      if (m) resolve(m[1]);
    });
    server.on('exit', (code) => reject(new Error(`server exited (${code}): ${log}`)));
  });
  const exited = new Promise((resolve) => server.on('exit', (code, signal) => resolve({code, signal})));
  return {server, address, exited, log: () => log};
}

function upload(client, name) {
  return new Promise((resolve, reject) => {
    const call = client.UploadMesh((err, response) => (err ? reject(err) : resolve(response)));
    const bytes = Buffer.concat([Buffer.from(positions.buffer), Buffer.from(faces.buffer)]);
    call.write({header: {format: 'MESH_FORMAT_RAW', name, num_vertices: 4, num_faces: 4,
                         total_bytes: bytes.length}});
    call.write({chunk: bytes});
    call.end();
  });
}

function geometry(client, meshId) {
  return new Promise((resolve, reject) => {
    const arrays = {};
    let header = null;
    const call = client.GetMeshGeometry({mesh_id: meshId}, new grpc.Metadata());
    call.on('data', (m) => {
      header = header || m;
      const c = m.chunk;
      if (!c || !c.array) return;
      const a = arrays[c.array] || (arrays[c.array] = {data: Buffer.alloc(c.total_bytes), filled: 0});
      assert.equal(c.offset, a.filled, `chunks of ${c.array} in order`);
      c.data.copy(a.data, a.filled);
      a.filled += c.data.length;
    });
    call.on('error', reject);
    call.on('end', () => resolve({header, arrays}));
  });
}

async function main() {
  const s = startServer();
  const address = await s.address;
  const client = new v1.FuzzyGeo(address, grpc.credentials.createInsecure());
  try {
    const first = await upload(client, 'tetrahedron');
    assert.match(first.mesh.mesh_id, /^[0-9a-f]{64}$/);
    assert.equal(first.mesh.stats.num_vertices, 4);
    assert.equal(first.mesh.stats.num_faces, 4);
    assert.equal(first.already_stored, false);
    const again = await upload(client, 'again');
    assert.equal(again.mesh.mesh_id, first.mesh.mesh_id);
    assert.equal(again.already_stored, true);
    const g = await geometry(client, first.mesh.mesh_id);
    assert.equal(g.header.num_vertices, 4);
    for (const [name, a] of Object.entries(g.arrays)) {
      assert.equal(a.filled, a.data.length, `all of ${name} arrived`);
    }
    const p = g.arrays.positions.data, f = g.arrays.faces.data;
    assert.deepEqual(new Float64Array(p.buffer, p.byteOffset, p.length / 8), positions);
    assert.deepEqual(new Int32Array(f.buffer, f.byteOffset, f.length / 4), faces);
    // An unknown id: NOT_FOUND with the server's message.
    await assert.rejects(geometry(client, 'a'.repeat(64)),
                         (e) => e.code === grpc.status.NOT_FOUND && e.details.length > 0);
  } finally {
    client.close();
    s.server.kill('SIGTERM');
  }
  const {code, signal} = await s.exited;
  assert.equal(code, 0, `server exit code ${code} (signal ${signal}); log:\n${s.log()}`);
  console.log('node client: upload, already_stored, geometry round trip, NOT_FOUND: ok');
}

main().catch((e) => {
  console.error(e);
  process.exit(1);
});
