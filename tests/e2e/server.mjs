// A real stsculpt-server on a free port with a temporary state dir, for the node tests (browser,
// contract): everything the run writes kept in one temporary folder.

import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { randomBytes } from 'node:crypto';

export const repoRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const serverBin = process.env.STSCULPT_SERVER_BIN ?? path.join(repoRoot, 'build/bin/stsculpt-server');

/** A temporary folder for everything the run writes; HOME, XDG dirs and TMPDIR point into it. */
export function scratch() {
	const dir = mkdtempSync(path.join(tmpdir(), 'stsculpt-e2e-'));
	for (const sub of ['home', 'config', 'cache', 'tmp', 'state', 'profile']) mkdirSync(path.join(dir, sub));
	const env = { ...process.env, HOME: path.join(dir, 'home'), XDG_CONFIG_HOME: path.join(dir, 'config'), XDG_CACHE_HOME: path.join(dir, 'cache'), TMPDIR: path.join(dir, 'tmp') };
	return { dir, env, remove: () => rmSync(dir, { recursive: true, force: true }) };
}

/**
 * Starts the server (`bin`) on port 0 and resolves once it listens (it prints the port it bound);
 * `args` go to the server after the others.
 * @returns {{url:string, token:string, stop:Function, api:Function}}
 */
export function startServer(work, { dataRoot = path.join(repoRoot, 'deploy/demo'), demo = true, webRoot = path.join(repoRoot, 'web_client'), bin = serverBin, args: extra = [] } = {}) {
	const token = randomBytes(16).toString('hex');
	const args = ['--host', '127.0.0.1', '--port', '0', '--data-root', dataRoot, '--state-dir', path.join(work.dir, 'state'),
		'--admin-token', token, '--web-root', webRoot, ...extra];
	if (demo) args.push('--demo');
	const child = spawn(bin, args, { env: work.env, stdio: ['ignore', 'pipe', 'pipe'] });
	let log = '';
	return new Promise((resolve, reject) => {
		const onData = (chunk) => {
			log += chunk;
			const m = /listening on (http:\/\/[^/\s]+)\//.exec(log);
			if (m) {
				child.stderr.off('data', onData);
				child.stderr.on('data', () => {});
				const url = m[1];
				resolve({
					url,
					token,
					child,
					log: () => log,
					/** A request to the API as the admin; resolves to {status, body}. */
					async api(method, route, body) {
						const res = await fetch(`${url}/api/v1${route}`, {
							method,
							headers: { Authorization: `Bearer ${token}`, ...(body ? { 'Content-Type': 'application/json' } : {}) },
							body: body ? JSON.stringify(body) : undefined,
						});
						const text = await res.text();
						let parsed = text;
						try { parsed = JSON.parse(text); } catch { /* not JSON */ }
						return { status: res.status, body: parsed, headers: res.headers };
					},
					stop: () => new Promise((done) => {
						if (child.exitCode !== null) return done();
						child.once('exit', done);
						child.kill('SIGTERM');
					}),
				});
			}
		};
		child.stderr.setEncoding('utf8');
		child.stderr.on('data', onData);
		child.stdout.resume();
		child.once('exit', (code) => reject(new Error(`stsculpt-server exited with ${code} before listening:\n${log}`)));
		child.once('error', reject);
	});
}
