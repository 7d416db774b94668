// node site_check.js BASE_URL PAGE...: open each page of the built site in headless Chromium; print one line per
// problem (a page that did not load, a console error, an uncaught exception, a failed request) and exit 1 if any.
const { chromium } = require('playwright-core');
(async () => {
  const [base, ...pages] = process.argv.slice(2);
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', headless: true,
    args: ['--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync'] });
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  let problems = 0, current = '';
  const problem = (what) => { problems += 1; console.log(`${current}: ${what}`); };
  page.on('console', m => { if (m.type() === 'error') problem(`console error: ${m.text().slice(0, 300)}`); });
  page.on('pageerror', e => problem(`page error: ${String(e).slice(0, 300)}`));
  page.on('response', r => { if (r.status() >= 400) problem(`${r.status()} for ${r.url()}`); });
  page.on('requestfailed', r => {  // a request cut short by the next page's navigation is no failure
    const why = r.failure() && r.failure().errorText;
    if (why !== 'net::ERR_ABORTED') problem(`request failed: ${r.url()} (${why})`);
  });
  for (const path of pages) {
    current = path;
    const response = await page.goto(base + path, { waitUntil: 'networkidle', timeout: 60000 });
    if (!response || !response.ok()) problem(`status ${response ? response.status() : 'none'}`);
  }
  await browser.close();
  console.log(`${pages.length} pages opened, ${problems} problems`);
  process.exit(problems ? 1 : 0);
})().catch(e => { console.error('ERR', e); process.exit(2); });
