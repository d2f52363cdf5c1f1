"""Click to zoom: a figure of the book shown narrower than drawn opens at its full size.

The book's text column is about 690 CSS pixels wide at a 1280 pixel window; a figure drawn
wider (the validity map, the explorer's still) is shrunk to it, its type with it. The script
:data:`ZOOM_SCRIPT`, inlined into every page of the book
(:mod:`formation_lib.course.book`), marks each such output image (a zoom-in cursor and a
tooltip); a click shows it over the page at its drawn size, scrollable, and a click or
Escape closes it. Nothing is fetched: the image is the page's own.
"""

from __future__ import annotations

#: The CSS class of an image that is shown shrunk, and of the full-size view.
SHRUNK_CLASS = "formation-zoomable"
VIEW_CLASS = "formation-zoom"

ZOOM_SCRIPT = f"""
(() => {{
  const shrunk = img => img.naturalWidth > img.clientWidth + 1;
  const mark = () => document.querySelectorAll('.cell_output img').forEach(img => {{
    const on = img.complete && shrunk(img);
    img.classList.toggle('{SHRUNK_CLASS}', on);
    img.style.cursor = on ? 'zoom-in' : '';
    img.title = on ? 'click to see it at full size' : '';
  }});
  const close = () => document.querySelectorAll('.{VIEW_CLASS}').forEach(v => v.remove());
  document.addEventListener('click', event => {{
    const img = event.target.closest && event.target.closest('img.{SHRUNK_CLASS}');
    if (!img || img.closest('.{VIEW_CLASS}')) return;
    event.preventDefault();
    const view = document.createElement('div');
    view.className = '{VIEW_CLASS}';
    view.style.cssText = 'position:fixed;inset:0;z-index:10000;overflow:auto;cursor:zoom-out;'
      + 'background:rgba(255,255,255,0.97)';
    const big = document.createElement('img');
    big.src = img.src;
    big.alt = img.alt;
    big.style.cssText = 'display:block;max-width:none;width:' + img.naturalWidth + 'px;margin:1em auto';
    view.appendChild(big);
    view.addEventListener('click', close);
    document.body.appendChild(view);
  }});
  document.addEventListener('keydown', event => {{ if (event.key === 'Escape') close(); }});
  window.addEventListener('load', mark);
  window.addEventListener('resize', mark);
  document.addEventListener('DOMContentLoaded', mark);
}})();
"""
