"""Headless Chromium (Debian's chromium and chromedriver) with WebGL through SwiftShader, and the
canvas reads the studio's browser tests share."""
from selenium import webdriver
from selenium.webdriver.chrome.service import Service

# How many canvas pixels differ from the background, a fingerprint of them, and the buffer size.
CANVAS_PIXELS = """
const canvas = document.querySelector('#viewport canvas');
const gl = canvas.getContext('webgl2') || canvas.getContext('webgl');
const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
const pixels = new Uint8Array(w * h * 4);
gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
let lit = 0, hash = 0;
for (let i = 0; i < pixels.length; i += 4) {
  const background = Math.abs(pixels[i] - 0x26) + Math.abs(pixels[i + 1] - 0x28) + Math.abs(pixels[i + 2] - 0x2c) < 12;
  if (!background) { lit++; hash = (hash * 31 + i + pixels[i] + pixels[i + 1]) | 0; }
}
return [lit, hash, w, h];
"""


def chromium(width=1400, height=800):
    options = webdriver.ChromeOptions()
    for argument in ["--headless=new", "--no-sandbox", "--disable-dev-shm-usage", f"--window-size={width},{height}",
                     "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"]:
        options.add_argument(argument)
    options.binary_location = "/usr/bin/chromium"
    driver = webdriver.Chrome(options=options, service=Service("/usr/bin/chromedriver"))
    # Reading back a frame of a quarter-million-triangle mesh in SwiftShader takes seconds on a busy
    # 2-core machine; the default script timeout (30 s) is not a bound the page promises.
    driver.set_script_timeout(300)
    return driver


def counter(driver, key):
    """A count the page keeps on <body data-KEY> (cooks, renders, loads, moves, saves)."""
    return int(driver.execute_script("return document.body.dataset[arguments[0]] || 0", key))
