// Fit… in the page runs here, in a worker: another instance of the page's module (the same
// model and fit), so that the seconds of model evaluations do not stop the page. The page
// posts the job as JSON; the worker answers with progress now and then, then the outcome.
import init, { peri_fit } from './peri.js';

const ready = init();

self.onmessage = async (e) => {
  await ready;
  let last = 0;
  const answer = peri_fit(e.data, (done, total) => {
    const now = performance.now();
    if (now - last > 100) {
      last = now;
      self.postMessage({ progress: [done, total] });
    }
  });
  self.postMessage({ answer });
};
