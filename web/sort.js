// Click a column header of a table.sortable to sort its rows; click again to
// reverse. Cells sort by their data-v attribute when present (numbers
// numerically), else by their text. No dependencies; works from file://.
(function () {
  "use strict";
  function key(cell) {
    var raw = cell.hasAttribute("data-v") ? cell.getAttribute("data-v") : cell.textContent.trim();
    var num = Number(raw);
    return raw !== "" && isFinite(num) ? { num: num } : { text: raw.toLowerCase() };
  }
  function compare(a, b) {
    if (a.num !== undefined && b.num !== undefined) return a.num - b.num;
    if (a.num !== undefined) return -1;
    if (b.num !== undefined) return 1;
    return a.text < b.text ? -1 : a.text > b.text ? 1 : 0;
  }
  function sortBy(table, th, column) {
    var body = table.tBodies[0];
    if (!body) return;
    var descending = !th.classList.contains("sorted-desc");
    var headers = th.parentNode.children;
    for (var i = 0; i < headers.length; i++) headers[i].classList.remove("sorted-asc", "sorted-desc");
    th.classList.add(descending ? "sorted-desc" : "sorted-asc");
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (ra, rb) {
      var ca = ra.cells[column], cb = rb.cells[column];
      if (!ca || !cb) return 0;
      var c = compare(key(ca), key(cb));
      return descending ? -c : c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  }
  var tables = document.querySelectorAll("table.sortable");
  Array.prototype.forEach.call(tables, function (table) {
    var head = table.tHead;
    if (!head || !head.rows.length) return;
    var row = head.rows[head.rows.length - 1];
    Array.prototype.forEach.call(row.cells, function (th, column) {
      th.title = th.title || "sort by " + th.textContent;
      th.addEventListener("click", function () { sortBy(table, th, column); });
    });
  });
})();
