"""``<style>`` sheets of an uploaded SVG: rules with simple selectors, matched with cssselect2.

Illustrator, Inkscape and Figma exports put their colours in a sheet (``.cls-1{fill:#e52;}``), so
without it every shape would come out black. tinycss2 parses the sheets; a rule is kept when every
selector of its list is one compound of type, universal, class and id selectors (``path``,
``.cls-1``, ``#leg``, ``g.arm``, ``rect, .a``): those match in time independent of the tree's
depth, unlike combinators, which a hostile file could nest to make matching explode. Anything else
is ignored with a fixed warning naming the kind of rule, never the file's text.

The cascade (CSS 2.2 section 6.4, SVG 2 section 6.7): presentation attributes count as author
rules of specificity zero that precede the sheet, so sheet rules override them; among sheet rules
higher specificity wins, then the later rule; the ``style`` attribute overrides the sheet;
``!important`` declarations override normal ones, the inline ones last. Only the properties the
loader reads (svg_style.PROPERTIES) are kept, as text for svg_style to parse.
"""

from __future__ import annotations

from collections import Counter

import cssselect2
import tinycss2
from cssselect2.parser import ClassSelector, CompoundSelector, IDSelector, LocalNameSelector, SelectorError, parse
from lxml import etree

from livesketch.errors import SketchError
from livesketch.svg.style import PROPERTIES, Declared

SVG_NS = "http://www.w3.org/2000/svg"
#: selectors kept over all sheets: matching costs (elements x matching selectors)
MAX_SELECTORS = 500
#: @-rules named in warnings; any other is one of "other @-rules" (the file's own names are never repeated)
KNOWN_AT_RULES = ("font-face", "media", "keyframes", "supports", "namespace", "page", "charset", "layer", "container")
_SIMPLE = (LocalNameSelector, ClassSelector, IDSelector)


def _simple(selector) -> bool:
    tree = selector.parsed_tree
    return (
        selector.pseudo_element is None
        and isinstance(tree, CompoundSelector)
        and all(isinstance(part, _SIMPLE) for part in tree.simple_selectors)
    )


def _declarations(content) -> tuple[dict[str, str], dict[str, str]]:
    normal: dict[str, str] = {}
    important: dict[str, str] = {}
    for item in tinycss2.parse_blocks_contents(content, skip_whitespace=True, skip_comments=True):
        if item.type == "declaration" and item.lower_name in PROPERTIES:
            (important if item.important else normal)[item.lower_name] = tinycss2.serialize(item.value).strip()
    return normal, important


def _sheet_text(style: etree._Element) -> str | None:
    kind = (style.get("type") or "text/css").strip().lower()
    return "".join(style.itertext()) if kind in ("text/css", "") else None


def _rules(text: str) -> list:
    """The sheet's top-level rules; a number too long for Python's int conversion is one line.

    tinycss2 turns every integer token into an int, which refuses more than
    ``sys.get_int_max_str_digits()`` digits with a ValueError; its tokenizer raises nothing else.
    """
    try:
        return tinycss2.parse_stylesheet(text, skip_whitespace=True, skip_comments=True)
    except ValueError:
        raise SketchError(
            "the SVG's <style> sheet has a number with too many digits to read; fix or remove that number"
        ) from None


class StyleSheet:
    """The document's ``<style>`` rules, matched against its elements."""

    def __init__(self, root: etree._Element, warnings: Counter) -> None:
        self._matcher = cssselect2.Matcher()
        self._count = 0
        for style in root.iter(f"{{{SVG_NS}}}style", "style"):
            text = _sheet_text(style)
            if text is None:
                warnings["ignored {n} <style> sheet(s) that are not CSS"] += 1
            else:
                self._add_sheet(text, warnings)
        self.by_element: dict[etree._Element, Declared] = self._match(root) if self._count else {}

    def _add_sheet(self, text: str, warnings: Counter) -> None:
        for rule in _rules(text):
            if rule.type == "at-rule" and rule.lower_at_keyword == "import":
                warnings["the <style> sheet's import of another file was ignored"] += 1
                continue
            if rule.type == "at-rule":
                name = rule.lower_at_keyword if rule.lower_at_keyword in KNOWN_AT_RULES else None
                warnings[
                    f"the <style> sheet's @{name} rule was ignored"
                    if name
                    else "the <style> sheet's other @-rules were ignored"
                ] += 1
                continue
            if rule.type != "qualified-rule":
                warnings["the <style> sheet has {n} part(s) that are not CSS rules; ignored them"] += 1
                continue
            try:
                selectors = list(parse(rule.prelude))
            except SelectorError:
                warnings["the <style> sheet has {n} rule(s) with a selector that is not valid CSS; ignored them"] += 1
                continue
            if not all(_simple(s) for s in selectors):
                warnings[
                    "the <style> sheet has {n} rule(s) with selectors other than type, class and id "
                    "(combinators, attributes or pseudo-classes); ignored them"
                ] += 1
                continue
            normal, important = _declarations(rule.content)
            if not normal and not important:
                continue  # sets nothing the loader reads (fonts, transitions, ...)
            for selector in selectors:
                if self._count >= MAX_SELECTORS:
                    warnings[
                        f"the <style> sheet has more than {MAX_SELECTORS} selectors; ignored {{n}} after those"
                    ] += 1
                    continue
                self._count += 1
                self._matcher.add_selector(cssselect2.compiler.CompiledSelector(selector), (normal, important))

    def _match(self, root: etree._Element) -> dict[etree._Element, Declared]:
        out: dict[etree._Element, Declared] = {}
        for wrapper in cssselect2.ElementWrapper.from_xml_root(root).iter_subtree():
            matches = self._matcher.match(wrapper)  # lowest specificity first, then sheet order
            if not matches:
                continue
            normal: dict[str, str] = {}
            important: dict[str, str] = {}
            for *_, (rule_normal, rule_important) in matches:
                normal.update(rule_normal)
                important.update(rule_important)
            out[wrapper.etree_element] = Declared(normal, important)
        return out
