"""Keep the rendered book fully offline and free of console errors.

Jupyter Book 1.x always loads sphinx-thebe (live code cells from a remote
kernel), whose inline script names a remote URL and is emitted twice, so the
browser reports "Identifier 'THEBE_JS_URL' has already been declared".  This
book is read offline and never launches a remote kernel, so the thebe scripts
are dropped from every page and duplicated inline scripts are removed.
"""


def _strip(app, pagename, templatename, context, doctree):
    scripts = context.get("script_files")
    if not scripts:
        return
    seen, kept = set(), []
    for js in scripts:
        filename = str(getattr(js, "filename", js) or "")
        attrs = getattr(js, "attributes", {}) or {}
        body = str(attrs.get("body", ""))
        if "thebe" in filename or "THEBE_JS_URL" in body:
            continue
        key = (filename, body)
        if key in seen:
            continue
        seen.add(key)
        kept.append(js)
    scripts[:] = kept


def setup(app):
    app.connect("html-page-context", _strip, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
